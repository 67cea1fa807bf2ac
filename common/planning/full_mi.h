#pragma once
/// Full mutual information (thesis Problem 1, eq. 2.7): the expectation, over every erasure pattern
/// b in {0,1}^(N T) with independent b_t^n ~ Bernoulli(beta_t^n), of the mutual information of the
/// measurements that reach the fusion center. Tractable only for tiny cases; it exists to validate
/// the modified mutual information (Problem 2).
///
/// Computed depth first over the measurement slots (t, n), time-major, carrying each target's
/// covariance down the tree: a prefix of the pattern is processed once for all its completions,
/// zero-probability branches are pruned, and a dropped measurement costs nothing.

#include <string>
#include <vector>

#include "common/planning/scenario.h"

namespace meshsense::planning {

/// Largest N * T the enumeration accepts (2^20 patterns per target).
inline constexpr int kMaxFullMiSlots = 20;

/// J_1 of a plan (indexed like s.vehicles; the betas from s.comm). Returns NaN and sets *error
/// on an invalid scenario or plan, or when N * T exceeds kMaxFullMiSlots.
double FullMutualInformation(const Scenario& s, const Plan& plan,
                             std::vector<double>* per_target = nullptr,
                             std::string* error = nullptr);

}  // namespace meshsense::planning
