#include "common/mesh/link_fit.h"

#include <algorithm>
#include <cmath>

#include <ceres/autodiff_first_order_function.h>
#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

namespace meshsense::mesh {

void LinkObservations::Add(double d, bool delivered) { AddCounts(d, delivered ? 1 : 0, 1); }

void LinkObservations::AddCounts(double d, uint64_t delivered, uint64_t sent) {
  if (!(d >= 0) || sent == 0) return;
  const int bin = std::min(kBins - 1, static_cast<int>(d / kBinM));
  sent_[bin] += static_cast<double>(sent);
  got_[bin] += static_cast<double>(std::min(delivered, sent));
  total_ += sent;
  delivered_ += std::min(delivered, sent);
}

void LinkObservations::Clear() { *this = LinkObservations(); }

namespace {

constexpr double kProbFloor = 1e-3;
constexpr double kOffsetMax = 0.3;
constexpr double kCenterMin = -1e4, kCenterMax = 1e5;      // [m]
constexpr double kLogWidthMin = 0.0, kLogWidthMax = 11.5;  // width 1 m .. 100 km
constexpr double kOffsetLogitMax = 30.0;

// Parameters: [center_m, log(width_m), t] with offset = kOffsetMax * sigmoid(t).
struct NegLogPosterior {
  const LinkObservations* obs;
  LinkPrior prior;
  double prior_t;

  template <class T>
  bool operator()(const T* p, T* cost) const {
    using std::erfc;
    using std::exp;
    using std::log;
    // The line search may probe far-away steps: each parameter is held in a range where every
    // term and derivative stays finite (a non-finite value there aborts inside Ceres's Wolfe
    // zoom, a CHECK, not an error return: docs/operations.md "Link-model fit").
    const T center = Clamp(p[0], kCenterMin, kCenterMax);
    const T width = exp(Clamp(p[1], kLogWidthMin, kLogWidthMax));
    const T offset =
        T(kOffsetMax) / (T(1.0) + exp(-Clamp(p[2], -kOffsetLogitMax, kOffsetLogitMax)));
    T nll(0.0);
    for (int b = 0; b < LinkObservations::kBins; ++b) {
      const double n = obs->sent(b);
      if (n <= 0) continue;
      const double k = obs->got(b);
      T beta = T(0.5) * erfc((T(LinkObservations::BinCenter(b)) - center) / width) - offset;
      if (beta < T(kProbFloor)) beta = T(kProbFloor) + T(0.0) * beta;  // keep the Jet type
      if (beta > T(1.0 - kProbFloor)) beta = T(1.0 - kProbFloor) + T(0.0) * beta;
      nll -= T(k) * log(beta) + T(n - k) * log(T(1.0) - beta);
    }
    const T dc = (center - T(prior.mean.center_m)) / T(prior.center_sd_m);
    const T dw = (log(width) - T(std::log(prior.mean.width_m))) / T(prior.log_width_sd);
    const T doff = (offset - T(prior.mean.offset)) / T(prior.offset_sd);
    cost[0] = nll + T(0.5) * (dc * dc + dw * dw + doff * doff);
    return true;
  }

  // x held in [lo, hi], keeping the Jet type (zero derivative outside).
  template <class T>
  static T Clamp(const T& x, double lo, double hi) {
    if (x < T(lo)) return T(lo) + T(0.0) * x;
    if (x > T(hi)) return T(hi) + T(0.0) * x;
    return x;
  }
};

}  // namespace

LinkFit FitLinkModel(const LinkObservations& obs, const LinkPrior& prior,
                     uint64_t min_observations) {
  LinkFit fit;
  fit.model = prior.mean;
  fit.observations = obs.total();
  if (obs.total() < min_observations) {
    fit.message = "too few observations (" + std::to_string(obs.total()) + " < " +
                  std::to_string(min_observations) + ")";
    return fit;
  }
  const double o0 = std::clamp(prior.mean.offset / kOffsetMax, 1e-6, 1 - 1e-6);
  double p[3] = {prior.mean.center_m, std::log(prior.mean.width_m), std::log(o0 / (1 - o0))};
  auto* f = new ceres::AutoDiffFirstOrderFunction<NegLogPosterior, 3>(
      new NegLogPosterior{&obs, prior, p[2]});
  ceres::GradientProblem problem(f);
  ceres::GradientProblemSolver::Options options;
  options.max_num_iterations = 200;
  options.logging_type = ceres::SILENT;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, p, &summary);
  if (!summary.IsSolutionUsable() || !std::isfinite(p[0]) || !std::isfinite(p[1])) {
    fit.message = "solver failed: " + summary.message;
    return fit;
  }
  fit.model = models::LinkModel::Erfc(
      std::clamp(p[0], kCenterMin, kCenterMax),
      std::exp(std::clamp(p[1], kLogWidthMin, kLogWidthMax)),
      kOffsetMax / (1 + std::exp(-std::clamp(p[2], -kOffsetLogitMax, kOffsetLogitMax))));
  fit.ok = true;
  fit.iterations = static_cast<int>(summary.iterations.size());
  fit.message = summary.message;
  double se = 0, ll = 0;
  for (int b = 0; b < LinkObservations::kBins; ++b) {
    const double n = obs.sent(b);
    if (n <= 0) continue;
    const double beta =
        std::clamp(fit.model.Beta(LinkObservations::BinCenter(b)), kProbFloor, 1 - kProbFloor);
    const double k = obs.got(b);
    se += n * (k / n - beta) * (k / n - beta);
    ll += k * std::log(beta) + (n - k) * std::log(1 - beta);
  }
  fit.rmse = std::sqrt(se / static_cast<double>(obs.total()));
  fit.log_likelihood = ll / static_cast<double>(obs.total());
  return fit;
}

}  // namespace meshsense::mesh
