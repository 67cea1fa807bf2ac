#include "common/estimation/estimator.h"

#include <cmath>

#include <Eigen/Cholesky>

namespace meshsense::estimation {

const char* ToString(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kInvalidInput:
      return "invalid-input";
    case Status::kNumericalFailure:
      return "numerical-failure";
    case Status::kNotInitialized:
      return "not-initialized";
    case Status::kNoConvergence:
      return "no-convergence";
    case Status::kRankDeficient:
      return "rank-deficient";
  }
  return "unknown";
}

RssiTuning RssiTuning::Thesis() {
  RssiTuning t;
  t.q = Vec4(1e-2, 1e-2, 5e-10, 5e-9).asDiagonal();
  t.p0 = Vec4(2e4, 2e4, 1e-7, 2e-4).asDiagonal();
  t.r_db2 = 9.0;
  t.step_s = 0.2;
  return t;
}

RssiTuning RssiTuning::Default() {
  RssiTuning t = Thesis();
  t.q(0, 0) = t.q(1, 1) = 1e-4;
  return t;
}

bool ValidRssiInput(double rssi_dbm, const Vec3& sensor) {
  if (!std::isfinite(rssi_dbm) || rssi_dbm < kMinRssiDbm || rssi_dbm > kMaxRssiDbm) return false;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(sensor[i]) || std::abs(sensor[i]) > kMaxCoordinateM) return false;
  }
  return true;
}

template <int N>
bool SymmetrizeAndCheck(Eigen::Matrix<double, N, N>* c) {
  Eigen::Matrix<double, N, N>& m = *c;
  if (!m.allFinite()) return false;
  m = 0.5 * (m + m.transpose()).eval();
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(m);
  if (llt.info() != Eigen::Success) return false;
  const auto d = llt.matrixLLT().diagonal();
  for (int i = 0; i < N; ++i) {
    if (!(d[i] > 0) || !std::isfinite(d[i])) return false;
  }
  return true;
}
template bool SymmetrizeAndCheck<2>(Eigen::Matrix<double, 2, 2>*);
template bool SymmetrizeAndCheck<4>(Eigen::Matrix<double, 4, 4>*);

bool ValidGaussian(const Vec4& mean, const Mat4& cov) {
  if (!mean.allFinite()) return false;
  Mat4 c = cov;
  if (!c.allFinite() ||
      (c - c.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, c.cwiseAbs().maxCoeff())) {
    return false;
  }
  return SymmetrizeAndCheck<4>(&c);
}

Status RssiEstimator::Record(Status s) {
  status_ = s;
  if (s != Status::kOk) ++rejected_;
  return s;
}

Status RssiEstimator::Reset(const Vec4& mean, const Mat4& cov) {
  if (!ValidGaussian(mean, cov)) return Record(Status::kInvalidInput);
  const Status s = DoReset(mean, cov);
  if (s == Status::kOk) initialized_ = true;
  return Record(s);
}

Status RssiEstimator::Predict(double dt_s) {
  if (!initialized_) return Record(Status::kNotInitialized);
  if (!std::isfinite(dt_s) || dt_s < 0 || dt_s > kMaxDtS) return Record(Status::kInvalidInput);
  return Record(DoPredict(dt_s));
}

Status RssiEstimator::Update(double rssi_dbm, const Vec3& sensor, double r_db2) {
  if (!initialized_) return Record(Status::kNotInitialized);
  if (!ValidRssiInput(rssi_dbm, sensor) || std::isnan(r_db2) || std::isinf(r_db2)) {
    return Record(Status::kInvalidInput);
  }
  const double r = r_db2 > 0 ? r_db2 : tuning_.r_db2;
  const Status s = DoUpdate(rssi_dbm, sensor, r);
  if (s == Status::kOk) ++updates_;
  return Record(s);
}

}  // namespace meshsense::estimation
