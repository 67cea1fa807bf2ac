#include "common/estimation/pf.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace meshsense::estimation {

namespace {
constexpr double kTwoPi = 6.283185307179586477;
constexpr double kInvLn10 = 0.434294481903251827651;
}  // namespace

RssiParticleFilter::RssiParticleFilter(const RssiTuning& tuning, const PfOptions& options)
    : RssiEstimator(tuning),
      options_(options),
      n_(std::max(1, options.particles)),
      rng_(options.seed) {
  for (Eigen::ArrayXd* a : {&px_, &py_, &pk_, &pa_, &lw_}) a->setZero(n_);
  for (auto& s : scratch_) s.setZero(n_);
  lw_.setConstant(-std::log(static_cast<double>(n_)));
}

void RssiParticleFilter::ApplyBounds() {
  pk_ = pk_.cwiseMax(options_.kappa_min_dbm).cwiseMin(options_.kappa_max_dbm);
  pa_ = pa_.cwiseMax(options_.alpha_min).cwiseMin(options_.alpha_max);
}

Status RssiParticleFilter::InitializeDisc(const Vec3& sensor, const Eigen::Vector2d& radio_mean,
                                          const Eigen::Matrix2d& radio_cov) {
  if (!ValidRssiInput(0.0, sensor) || !radio_mean.allFinite() || !radio_cov.allFinite()) {
    return Record(Status::kInvalidInput);
  }
  Eigen::LLT<Eigen::Matrix2d> llt(0.5 * (radio_cov + radio_cov.transpose()));
  if (llt.info() != Eigen::Success) return Record(Status::kInvalidInput);
  const Eigen::Matrix2d l = llt.matrixL();
  const double r0 = options_.listen_radius_m;
  for (int i = 0; i < n_; ++i) {
    const double rad = r0 * std::sqrt(rng_.Uniform());
    const double th = kTwoPi * rng_.Uniform();
    px_[i] = sensor[0] + rad * std::cos(th);
    py_[i] = sensor[1] + rad * std::sin(th);
    const Eigen::Vector2d g(rng_.Normal(), rng_.Normal());
    const Eigen::Vector2d ka = radio_mean + l * g;
    pk_[i] = ka[0];
    pa_[i] = ka[1];
  }
  ApplyBounds();
  lw_.setConstant(-std::log(static_cast<double>(n_)));
  ComputeMoments();
  MarkInitialized();
  return Record(Status::kOk);
}

Status RssiParticleFilter::DoReset(const Vec4& mean, const Mat4& cov) {
  Eigen::LLT<Mat4> llt(cov);
  if (llt.info() != Eigen::Success) return Status::kInvalidInput;
  const Mat4 l = llt.matrixL();
  for (int i = 0; i < n_; ++i) {
    const Vec4 g(rng_.Normal(), rng_.Normal(), rng_.Normal(), rng_.Normal());
    const Vec4 p = mean + l * g;
    px_[i] = p[0];
    py_[i] = p[1];
    pk_[i] = p[2];
    pa_[i] = p[3];
  }
  ApplyBounds();
  lw_.setConstant(-std::log(static_cast<double>(n_)));
  ComputeMoments();
  return Status::kOk;
}

Status RssiParticleFilter::DoPredict(double dt_s) {
  const double f = dt_s / tuning_.step_s;
  if (f == 0) return Status::kOk;
  // Diagonal process noise per component (Q of the thesis is diagonal; off-diagonal terms ignored).
  const double sd[4] = {
      std::sqrt(std::max(0.0, tuning_.q(0, 0) * f)), std::sqrt(std::max(0.0, tuning_.q(1, 1) * f)),
      std::sqrt(std::max(0.0, tuning_.q(2, 2) * f)), std::sqrt(std::max(0.0, tuning_.q(3, 3) * f))};
  Eigen::ArrayXd* comp[4] = {&px_, &py_, &pk_, &pa_};
  for (int d = 0; d < 4; ++d) {
    if (sd[d] == 0) continue;
    double* v = comp[d]->data();
    for (int i = 0; i < n_; ++i) v[i] += sd[d] * rng_.Normal();
  }
  ApplyBounds();
  ComputeMoments();
  return Status::kOk;
}

Status RssiParticleFilter::DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) {
  // log w += -(z - h)^2 / (2 R), h = kappa - 10 alpha log10(r), r^2 = dx^2 + dy^2 + z_s^2.
  Eigen::ArrayXd& r2 = scratch_[0];
  Eigen::ArrayXd& lw = scratch_[1];
  const double min_r2 = models::kMinRangeM * models::kMinRangeM;
  r2 = ((px_ - sensor[0]).square() + (py_ - sensor[1]).square() + sensor[2] * sensor[2])
           .cwiseMax(min_r2);
  // 10 log10(r) = 5 log10(r^2) = 5 ln(r^2) / ln 10.
  r2 = r2.log();
  lw = lw_ - (0.5 / r_db2) * (rssi_dbm - (pk_ - (5.0 * kInvLn10) * pa_ * r2)).square();
  const double mx = lw.maxCoeff();
  if (!std::isfinite(mx)) return Status::kNumericalFailure;
  Eigen::ArrayXd& w = scratch_[2];
  w = (lw - mx).exp();
  const double sum = w.sum();
  if (!(sum > 0) || !std::isfinite(sum)) return Status::kNumericalFailure;
  lw_ = lw - (mx + std::log(sum));
  const double w2 = w.square().sum();
  ess_ = sum * sum / w2;
  if (ess_ < options_.ess_fraction * n_) {
    Resample();
    Roughen();
    ApplyBounds();
    ess_ = n_;
  }
  ComputeMoments();
  return Status::kOk;
}

void RssiParticleFilter::Resample() {
  // Systematic resampling: one uniform offset, N evenly spaced pointers into the CDF.
  Eigen::ArrayXd& w = scratch_[2];
  w = lw_.exp();
  const double total = w.sum();
  const double step = total / n_;
  double u = rng_.Uniform() * step;
  double c = w[0];
  int j = 0;
  for (int i = 0; i < n_; ++i) {
    while (u > c && j < n_ - 1) c += w[++j];
    scratch_[0][i] = px_[j];
    scratch_[1][i] = py_[j];
    scratch_[3][i] = pk_[j];
    scratch_[4][i] = pa_[j];
    u += step;
  }
  px_.swap(scratch_[0]);
  py_.swap(scratch_[1]);
  pk_.swap(scratch_[3]);
  pa_.swap(scratch_[4]);
  lw_.setConstant(-std::log(static_cast<double>(n_)));
  ++resamples_;
}

void RssiParticleFilter::Roughen() {
  const double scale = options_.roughening_k * std::pow(static_cast<double>(n_), -0.25);
  Eigen::ArrayXd* comp[4] = {&px_, &py_, &pk_, &pa_};
  for (auto* c : comp) {
    const double sd = scale * (c->maxCoeff() - c->minCoeff());
    if (!(sd > 0)) continue;
    double* v = c->data();
    for (int i = 0; i < n_; ++i) v[i] += sd * rng_.Normal();
  }
}

void RssiParticleFilter::ComputeMoments() {
  Eigen::ArrayXd& w = scratch_[2];
  w = lw_.exp();
  const double s = w.sum();
  w /= s;
  Vec4 m((w * px_).sum(), (w * py_).sum(), (w * pk_).sum(), (w * pa_).sum());
  const Eigen::ArrayXd* comp[4] = {&px_, &py_, &pk_, &pa_};
  Mat4 c;
  for (int a = 0; a < 4; ++a) {
    for (int b = a; b < 4; ++b) {
      c(a, b) = c(b, a) = (w * (*comp[a] - m[a]) * (*comp[b] - m[b])).sum();
    }
  }
  mean_ = m;
  cov_ = c;
}

}  // namespace meshsense::estimation
