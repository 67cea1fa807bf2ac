// The utility's filter kernel, shared by utility.cc (the evaluator) and utility_kernel.cc (its
// vector clones). Internal to the planning library: not part of its interface.
#pragma once

#include <cstddef>

#include "common/planning/utility.h"

namespace meshsense::planning::detail {

// The filters of RunFilters, kLanes targets side by side in GCC vector types (docs/planning.md,
// "Scale"). Each lane performs exactly the operations of the per-target Eigen loop this replaced
// (v = P h summed over the columns in order, h.v as (h0 v0 + h2 v2) + (h1 v1 + h3 v3), d = 1 + w
// h.v, P -= ((w / d) v) v^T, prod *= d), each with IEEE rounding, and utility_kernel.cc is compiled
// with -ffp-contract=off so that no multiply-add is fused: the utilities are bit-identical to the
// scalar loop, and the clones differ only in vector width.
constexpr int kLanes = 8;  // targets per group (the layout); each clone uses native vectors
constexpr int kMaxGroups = (kMaxTargets + kLanes - 1) / kLanes;

struct FilterArgs {
  int steps = 0;
  int slots = 0;
  int cand = -1;
  int targets = 0;
  int lanes = 0;                 // targets padded to a multiple of kLanes
  const double* rows = nullptr;  // slot k's rows at rows + k * row_stride, [t][c][j]
  size_t row_stride = 0;
  const double* cand_rows = nullptr;  // [t][c][j]
  const double* beta = nullptr;       // [t][k]
  const double* prior = nullptr;      // [e][j]
  const char* cv = nullptr;           // [j]
  const char* group_cv = nullptr;     // [group]: 0 no, 1 some, 2 all lanes constant-velocity
  const Vec4* rssi_q = nullptr;
  const Mat4* bearing_q = nullptr;
  double dt = 0;
  // With `start`: resume at step t0 just before the candidate's measurement, from that state
  // (StateSize(lanes) doubles: covariances [group][e][lane], then prod[lane], then
  // log_acc[lane]); else from the priors at step 0.
  int t0 = 0;
  const double* start = nullptr;
  // If set (and cand >= 0), the state just before the candidate's measurement at each step t is
  // copied to record + t * StateSize(lanes).
  double* record = nullptr;
};

constexpr size_t StateSize(int lanes) { return static_cast<size_t>(18) * lanes; }

using FilterFn = double (*)(const FilterArgs&, double* per_target);

// The widest clone the CPU runs (AVX-512, AVX2, else the baseline), or the baseline one while
// UseGenericFilterKernel(true) is in force.
FilterFn BestFilter();

}  // namespace meshsense::planning::detail
