#include "common/planning/utility_kernel.h"

#include <atomic>
#include <cstring>

namespace meshsense::planning {

namespace detail {

namespace {

typedef double Vec2d __attribute__((vector_size(2 * sizeof(double))));  // SSE2 / NEON
typedef double Vec4d __attribute__((vector_size(4 * sizeof(double))));  // AVX2
typedef double Vec8d __attribute__((vector_size(8 * sizeof(double))));  // AVX-512

// P <- F P F^T + Q for the constant-velocity F = [I dt I; 0 I].
inline void PredictCv(double dt, const Mat4& q, Mat4* pp) {
  Mat4& p = *pp;
  // Columns then rows: A = F P, then A F^T.
  p.row(0) += dt * p.row(2);
  p.row(1) += dt * p.row(3);
  p.col(0) += dt * p.col(2);
  p.col(1) += dt * p.col(3);
  p += q;
}

template <typename V>
[[gnu::always_inline]] inline void LoadLanes(const double* p, V* v) {
  std::memcpy(v, p, sizeof *v);
}

template <typename V>
[[gnu::always_inline]] inline void StoreLanes(double* p, const V& v) {
  std::memcpy(p, &v, sizeof v);
}

// One vehicle's measurement of a group of targets: p[e * kLanes + lane] (e = col * 4 + row),
// rows[c * lanes + lane], weight w = beta > 0, in vectors V of the clone's width. Lanes with
// h P h^T <= 0 (e.g. a zero row) are left as they are, as the scalar loop skips them.
template <typename V>
[[gnu::always_inline]] inline void UpdateGroup(double* p, double* prod, const double* rows,
                                               int lanes, double w) {
  constexpr int kWidth = sizeof(V) / sizeof(double);
  for (int o = 0; o < kLanes; o += kWidth) {
    // P is read from memory where it is used (not copied into an array of vectors, which the
    // narrower clones would spill).
    V h0, h1, h2, h3, pr;
    LoadLanes(rows + o, &h0);
    LoadLanes(rows + lanes + o, &h1);
    LoadLanes(rows + 2 * lanes + o, &h2);
    LoadLanes(rows + 3 * lanes + o, &h3);
    LoadLanes(prod + o, &pr);
    V v[4];
    for (int i = 0; i < 4; ++i) {
      V a0, a1, a2, a3;
      LoadLanes(p + i * kLanes + o, &a0);
      LoadLanes(p + (4 + i) * kLanes + o, &a1);
      LoadLanes(p + (8 + i) * kLanes + o, &a2);
      LoadLanes(p + (12 + i) * kLanes + o, &a3);
      v[i] = ((a0 * h0 + a1 * h1) + a2 * h2) + a3 * h3;
    }
    const V sv = (h0 * v[0] + h2 * v[2]) + (h1 * v[1] + h3 * v[3]);
    const V zero = {};
    const auto on = sv > zero;
    const V d = 1.0 + w * sv;
    const V c = w / d;
    V cv[4];
    for (int i = 0; i < 4; ++i) cv[i] = c * v[i];
    // AVX-512 masks the stores for free; narrower clones blend only when a lane is skipped.
    bool all = sizeof(V) < 64;
    for (int l = 0; all && l < kWidth; ++l) all = on[l] != 0;
    if (all) {
      StoreLanes(prod + o, V(pr * d));
      for (int col = 0; col < 4; ++col)
        for (int i = 0; i < 4; ++i) {
          V x;
          LoadLanes(p + (col * 4 + i) * kLanes + o, &x);
          StoreLanes(p + (col * 4 + i) * kLanes + o, V(x - cv[i] * v[col]));
        }
      continue;
    }
    StoreLanes(prod + o, V(on ? pr * d : pr));
    for (int col = 0; col < 4; ++col)
      for (int i = 0; i < 4; ++i) {
        V x;
        LoadLanes(p + (col * 4 + i) * kLanes + o, &x);
        StoreLanes(p + (col * 4 + i) * kLanes + o, V(on ? x - cv[i] * v[col] : x));
      }
  }
}

template <typename V>
[[gnu::always_inline]] inline double FilterKernel(const FilterArgs& a, double* per_target) {
  const int lanes = a.lanes, groups = lanes / kLanes;
  const size_t state_size = StateSize(lanes);
  alignas(64) double state[StateSize(kMaxGroups * kLanes)];
  double* p = state;                     // [group][e][lane]
  double* prod = state + 16 * lanes;     // [lane]
  double* log_acc = state + 17 * lanes;  // [lane]
  if (a.start) {
    std::memcpy(state, a.start, state_size * sizeof(double));
  } else {
    for (int g = 0; g < groups; ++g)
      for (int e = 0; e < 16; ++e)
        std::memcpy(&p[(g * 16 + e) * kLanes], a.prior + e * lanes + g * kLanes,
                    kLanes * sizeof(double));
    for (int j = 0; j < lanes; ++j) {
      prod[j] = 1.0;
      log_acc[j] = 0.0;
    }
  }
  const Vec4& q = *a.rssi_q;
  for (int t = a.start ? a.t0 : 0; t < a.steps; ++t) {
    const bool resumed = a.start && t == a.t0;  // prediction and earlier slots done
    for (int g = 0; g < groups && !resumed; ++g) {
      double* pg = &p[g * 16 * kLanes];
      if (!a.group_cv[g]) {
        for (int i = 0; i < 4; ++i)
          for (int o = 0; o < kLanes; o += static_cast<int>(sizeof(V) / sizeof(double))) {
            V x;
            LoadLanes(pg + i * 5 * kLanes + o, &x);
            StoreLanes(pg + i * 5 * kLanes + o, V(x + q[i]));
          }
        continue;
      }
      if (a.group_cv[g] == 2) {  // every lane constant-velocity: PredictCv lane by lane
        constexpr int kWidth = sizeof(V) / sizeof(double);
        const double dt = a.dt;
        const Mat4& bq = *a.bearing_q;
        for (int o = 0; o < kLanes; o += kWidth) {
          auto axpy = [&](int dst, int src) {  // P[dst] += dt P[src], entries e = col * 4 + row
            V x, y;
            LoadLanes(pg + dst * kLanes + o, &x);
            LoadLanes(pg + src * kLanes + o, &y);
            StoreLanes(pg + dst * kLanes + o, V(x + dt * y));
          };
          for (int c = 0; c < 4; ++c) axpy(c * 4 + 0, c * 4 + 2);  // row 0 += dt row 2
          for (int c = 0; c < 4; ++c) axpy(c * 4 + 1, c * 4 + 3);  // row 1 += dt row 3
          for (int r = 0; r < 4; ++r) axpy(0 * 4 + r, 2 * 4 + r);  // col 0 += dt col 2
          for (int r = 0; r < 4; ++r) axpy(1 * 4 + r, 3 * 4 + r);  // col 1 += dt col 3
          for (int e = 0; e < 16; ++e) {
            V x;
            LoadLanes(pg + e * kLanes + o, &x);
            StoreLanes(pg + e * kLanes + o, V(x + bq(e % 4, e / 4)));
          }
        }
        continue;
      }
      for (int l = 0; l < kLanes; ++l) {  // mixed: one target at a time, as the scalar loop
        if (!a.cv[g * kLanes + l]) {
          for (int i = 0; i < 4; ++i) pg[i * 5 * kLanes + l] += q[i];
          continue;
        }
        Mat4 m;
        for (int e = 0; e < 16; ++e) m(e % 4, e / 4) = pg[e * kLanes + l];
        PredictCv(a.dt, *a.bearing_q, &m);
        for (int e = 0; e < 16; ++e) pg[e * kLanes + l] = m(e % 4, e / 4);
      }
    }
    for (int k = resumed ? a.cand : 0; k < a.slots; ++k) {
      if (k == a.cand && a.record)
        std::memcpy(a.record + t * state_size, state, state_size * sizeof(double));
      const double w = a.beta[t * kMaxVehicles + k];
      if (!(w > 0.0)) continue;
      const double* rows = (k == a.cand ? a.cand_rows : a.rows + k * a.row_stride) + t * 4 * lanes;
      for (int g = 0; g < groups; ++g)
        UpdateGroup<V>(&p[g * 16 * kLanes], &prod[g * kLanes], rows + g * kLanes, lanes, w);
    }
    for (int j = 0; j < lanes; ++j)
      if (prod[j] > 1e200) {
        log_acc[j] += std::log(prod[j]);
        prod[j] = 1.0;
      }
  }
  double total = 0.0;
  for (int j = 0; j < a.targets; ++j) {
    const double jt = 0.5 * (log_acc[j] + std::log(prod[j]));
    if (per_target) per_target[j] = jt;
    total += jt;
  }
  return total;
}

using FilterFn = double (*)(const FilterArgs&, double*);

double FilterGeneric(const FilterArgs& a, double* per_target) {
  return FilterKernel<Vec2d>(a, per_target);
}

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx2"))) double FilterAvx2(const FilterArgs& a, double* per_target) {
  return FilterKernel<Vec4d>(a, per_target);
}
__attribute__((target("avx512f"))) double FilterAvx512(const FilterArgs& a, double* per_target) {
  return FilterKernel<Vec8d>(a, per_target);
}
#endif

std::atomic<bool> g_generic_filters{false};

}  // namespace

FilterFn BestFilter() {
#if defined(__x86_64__) || defined(__i386__)
  static const FilterFn best = __builtin_cpu_supports("avx512f") ? FilterAvx512
                               : __builtin_cpu_supports("avx2")  ? FilterAvx2
                                                                 : FilterGeneric;
#else
  static const FilterFn best = FilterGeneric;
#endif
  return g_generic_filters.load(std::memory_order_relaxed) ? FilterGeneric : best;
}

}  // namespace detail

void UseGenericFilterKernel(bool on) { detail::g_generic_filters.store(on); }

}  // namespace meshsense::planning
