#pragma once
/// Estimators of one stationary RF emitter from RSSI (thesis ch. 5, Appendix A.2).
///
/// State x = [x_m, y_m, kappa_dbm, alpha] (North, East, reference power, path-loss exponent),
/// random walk x+ = x + w; measurement h(x, s) = kappa - 10 alpha log10(r), r the 3-D range from
/// the emitter on the ground to the sensor s = [x, y, z] (common/models/rssi.h). Every filter sits
/// behind RssiEstimator: Reset, Predict, Update, mean, covariance, status. Steady-state calls never
/// throw: a NaN/inf/out-of-range input, or an update that would leave the covariance not positive
/// definite, returns a Status and leaves the state exactly as it was.

#include <cstdint>

#include <Eigen/Core>

#include "common/models/rssi.h"

namespace meshsense::estimation {

using models::Mat4;
using models::Vec3;
using models::Vec4;

enum class Status : uint8_t {
  kOk = 0,
  kInvalidInput,      ///< NaN/inf or out-of-range argument; state unchanged
  kNumericalFailure,  ///< the result was not finite or its covariance not positive definite;
                      ///< state unchanged
  kNotInitialized,    ///< Reset (or the particle filter's initialisation) has not been called
  kNoConvergence,     ///< batch: the solver stopped before converging (the estimate is usable)
  kRankDeficient,     ///< batch: the covariance came from the rank-deficient fallback
};

/// A short name for logs ("ok", "invalid-input", ...).
const char* ToString(Status s);

/// Filter tuning, thesis eq. 5.1-5.3. Q is the process noise of one step of `step_s` seconds;
/// Predict(dt) adds Q * dt / step_s. The thesis runs one time update per beacon (5 Hz).
struct RssiTuning {
  Mat4 q;               ///< process noise per step [m^2, m^2, dB^2, 1]
  double step_s = 0.2;  ///< the step Q is given for [s]
  Mat4 p0;              ///< initial covariance
  double r_db2 = 9.0;   ///< measurement variance [dB^2]

  /// Q = diag(1e-2, 1e-2, 5e-10, 5e-9), P0 = diag(2e4, 2e4, 1e-7, 2e-4), R = 9.
  static RssiTuning Thesis();
  /// meshsense's default: the thesis's P0, R and radio-parameter Q, but position process noise
  /// 1e-4 m^2 per step instead of 1e-2 (the emitter is stationary; with 1e-2 per 5 Hz beacon the
  /// filters end conservative, ANEES ~1.1; chosen on held-out seeds, see docs/estimation.md).
  static RssiTuning Default();
};

/// One RSSI sample as it travels through the system. (vehicle, seq) identifies it uniquely.
struct RssiMeasurement {
  uint32_t vehicle = 0;
  uint64_t seq = 0;
  int64_t stamp_ns = 0;        ///< when the beacon was received [ns since the Unix epoch]
  double rssi_dbm = 0;         ///< received power [dBm]
  Vec3 sensor = Vec3::Zero();  ///< receiver position in the local frame [m]
  double r_db2 = 0;            ///< measurement variance [dB^2]; 0 means the estimator's default
};

/// Input limits: anything outside is rejected with kInvalidInput.
inline constexpr double kMinRssiDbm = -200.0;
inline constexpr double kMaxRssiDbm = 60.0;
inline constexpr double kMaxCoordinateM = 1e7;
inline constexpr double kMaxDtS = 1e6;

/// True if rssi and sensor are finite and inside the limits above.
bool ValidRssiInput(double rssi_dbm, const Vec3& sensor);
/// True if the mean is finite and the covariance symmetric positive definite.
bool ValidGaussian(const Vec4& mean, const Mat4& cov);

/// The interface of the sequential RSSI filters (EKF, UKF, 2-state UKF, particle filter).
/// Non-virtual entry points validate the input, count, and record status(); the filters implement
/// the Do* hooks, which only run on valid input and must leave the state unchanged on failure.
class RssiEstimator {
 public:
  explicit RssiEstimator(const RssiTuning& tuning) : tuning_(tuning) {}
  virtual ~RssiEstimator() = default;

  /// Short identifier ("ekf", "ukf", "ukf2", "pf").
  virtual const char* name() const = 0;

  /// Sets the estimate; kInvalidInput unless mean is finite and cov positive definite.
  Status Reset(const Vec4& mean, const Mat4& cov);
  /// Time update over dt_s >= 0 seconds (random walk, P += Q dt / step).
  Status Predict(double dt_s);
  /// Measurement update with variance r_db2 (<= 0: the tuning's R).
  Status Update(double rssi_dbm, const Vec3& sensor, double r_db2 = 0);
  Status Update(const RssiMeasurement& m) { return Update(m.rssi_dbm, m.sensor, m.r_db2); }

  virtual Vec4 mean() const = 0;
  virtual Mat4 covariance() const = 0;
  /// Status of the last Reset/Predict/Update call (kNotInitialized before the first Reset).
  Status status() const { return status_; }
  bool initialized() const { return initialized_; }

  const RssiTuning& tuning() const { return tuning_; }
  int64_t updates() const { return updates_; }    ///< successful measurement updates
  int64_t rejected() const { return rejected_; }  ///< calls that returned an error

 protected:
  virtual Status DoReset(const Vec4& mean, const Mat4& cov) = 0;
  virtual Status DoPredict(double dt_s) = 0;
  virtual Status DoUpdate(double rssi_dbm, const Vec3& sensor, double r_db2) = 0;
  /// For filters that initialise themselves (the particle filter's disc).
  void MarkInitialized() { initialized_ = true; }
  /// Records s as status() (and counts it as rejected unless kOk); returns s.
  Status Record(Status s);

  RssiTuning tuning_;

 private:
  Status status_ = Status::kNotInitialized;
  bool initialized_ = false;
  int64_t updates_ = 0;
  int64_t rejected_ = 0;
};

/// Symmetrises c in place and returns whether its Cholesky factorisation succeeds with a finite,
/// strictly positive diagonal.
template <int N>
bool SymmetrizeAndCheck(Eigen::Matrix<double, N, N>* c);

}  // namespace meshsense::estimation
