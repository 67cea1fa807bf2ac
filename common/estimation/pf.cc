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
  w_.setConstant(n_, 1.0 / n_);
  tmp_.setZero(n_);
  fscratch_.setZero(n_);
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
  w_.setConstant(1.0 / n_);
  Invalidate();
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
  w_.setConstant(1.0 / n_);
  Invalidate();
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
  Invalidate();
  return Status::kOk;
}

Status RssiParticleFilter::DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) {
  // log w += -(z - h)^2 / (2 R), h = kappa - 10 alpha log10(r), r^2 = dx^2 + dy^2 + z_s^2.
  Eigen::ArrayXd& l = scratch_[0];
  Eigen::ArrayXd& lw = scratch_[1];
  Eigen::ArrayXd& w = scratch_[2];
  const double min_r2 = models::kMinRangeM * models::kMinRangeM;
  // The logarithm and the exponential below are evaluated in single precision (4 lanes instead of
  // 2): relative error ~1e-7, i.e. ~1e-5 dB on h and 1e-7 on a weight, far below the 3 dB noise.
  fscratch_ = ((px_ - sensor[0]).square() + (py_ - sensor[1]).square() + sensor[2] * sensor[2])
                  .max(min_r2)
                  .cast<float>();
  l = fscratch_.log().cast<double>();
  // 10 log10(r) = 5 ln(r^2) / ln 10.
  lw = lw_ - (0.5 / r_db2) * (rssi_dbm - pk_ + (5.0 * kInvLn10) * pa_ * l).square();
  const double mx = lw.maxCoeff();
  if (!std::isfinite(mx)) return Status::kNumericalFailure;
  fscratch_ = (lw - mx).cast<float>();
  w = fscratch_.exp().cast<double>();
  const double sum = w.sum();
  if (!(sum > 0) || !std::isfinite(sum)) return Status::kNumericalFailure;
  lw_ = lw - (mx + std::log(sum));
  w_ = w * (1.0 / sum);
  ess_ = 1.0 / w_.square().sum();
  if (ess_ < options_.ess_fraction * n_) {
    Resample();
    Roughen();
    ApplyBounds();
    ess_ = n_;
  }
  Invalidate();
  return Status::kOk;
}

void RssiParticleFilter::Resample() {
  // Systematic resampling: one uniform offset, N evenly spaced pointers into the CDF.
  const Eigen::ArrayXd& w = w_;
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
  w_.setConstant(1.0 / n_);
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

Vec4 RssiParticleFilter::mean() const {
  if (!mean_valid_) {
    mean_ = Vec4((w_ * px_).sum(), (w_ * py_).sum(), (w_ * pk_).sum(), (w_ * pa_).sum());
    mean_valid_ = true;
  }
  return mean_;
}

Mat4 RssiParticleFilter::covariance() const {
  if (!cov_valid_) {
    const Vec4 m = mean();
    const Eigen::ArrayXd* comp[4] = {&px_, &py_, &pk_, &pa_};
    Mat4 c;
    for (int a = 0; a < 4; ++a) {
      tmp_ = *comp[a] - m[a];
      for (int b = a; b < 4; ++b) {
        c(a, b) = c(b, a) = (w_ * tmp_ * (*comp[b] - m[b])).sum();
      }
    }
    cov_ = c;
    cov_valid_ = true;
  }
  return cov_;
}

}  // namespace meshsense::estimation
