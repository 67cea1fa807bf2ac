#pragma once
/// Measurement simulator for experiments and tests: aircraft trajectories (orbits, an irregular
/// waypoint pattern like the thesis's unplanned flights, ch. 6.1), beacons at a fixed rate (5 Hz)
/// received within the listening radius, Gaussian RSSI noise and optional quantisation to the
/// RFM22B receiver byte (eq. 4.1). Deterministic for a given Rng seed. Frames and units as in
/// common/models: x North, y East, z Up [m], heading from North towards East [rad], time [s].

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/estimation/estimator.h"
#include "common/estimation/random.h"
#include "common/models/unicycle.h"

namespace meshsense::estimation {

struct SensorPose {
  double t_s = 0;
  Vec3 position = Vec3::Zero();  ///< [m], z above ground level
  double psi_rad = 0;
};
using Trajectory = std::vector<SensorPose>;

struct OrbitOptions {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius_m = 200.0;
  double altitude_m = 100.0;
  double v0_mps = 18.0;
  bool clockwise = true;  ///< seen from above, x North / y East (clockwise = turning right)
  double phase_rad = 0;   ///< bearing of the start point from the centre
};
/// Circular orbit sampled every dt_s for duration_s (inclusive of t = 0).
Trajectory Orbit(const OrbitOptions& o, double duration_s, double dt_s);

struct WaypointOptions {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< the pattern is drawn around this point
  double min_radius_m = 50.0;  ///< waypoints uniformly in this annulus around the centre
  double max_radius_m = 450.0;
  double altitude_m = 100.0;
  models::Airframe airframe = models::Airframe::Tempest();
  double capture_radius_m = 60.0;  ///< a waypoint is reached within this distance
  double max_leg_s = 90.0;         ///< a new waypoint is drawn after this long on one leg
  double heading_gain = 1.0;       ///< turn rate = gain * heading error, saturated [1/s]
};
/// The aircraft flies the exact unicycle (models::UnicycleStep) towards a sequence of random
/// waypoints, turn rate limited to the airframe's omega_max.
Trajectory WaypointPattern(const WaypointOptions& o, const models::Pose2& start, double duration_s,
                           double dt_s, Rng& rng);

/// Turn rate that steers `pose` towards `target`: gain * wrapped heading error, |u| <= omega_max.
double SteerTowards(const models::Pose2& pose, const Eigen::Vector2d& target, double omega_max_rps,
                    double gain = 1.0);

struct BeaconOptions {
  double rate_hz = 5.0;  ///< beacons per second (thesis: 5)
  double sigma_db = models::kSigmaDb;
  bool quantize = false;           ///< round to the receiver byte and back (eq. 4.1)
  double listen_radius_m = 800.0;  ///< 3-D range beyond which nothing is received
  uint32_t vehicle = 0;
  uint64_t first_seq = 0;
  int64_t t0_ns = 0;  ///< stamp of t = 0
};

/// One noisy RSSI sample of the emitter at the sensor [dBm].
double SimulateRssi(const Vec4& emitter, const Vec3& sensor, double sigma_db, bool quantize,
                    Rng& rng);

/// Beacons every 1/rate_hz along the trajectory (positions interpolated linearly), kept when the
/// 3-D range is within the listening radius; seq counts the received ones from first_seq.
std::vector<RssiMeasurement> SimulateBeacons(const Trajectory& trajectory, const Vec4& emitter,
                                             const BeaconOptions& o, Rng& rng);

/// A reproducible data set for benchmarks and solver comparisons: vehicles 0, 1, ... each fly
/// WaypointPattern for 300 s (altitudes alternating 100 m / 120 m) around an emitter at
/// (120, -80) with the thesis's radio truth, beacons at 5 Hz, sigma 2.9 dB, until n measurements.
std::vector<RssiMeasurement> BenchmarkMeasurements(int n, uint64_t seed = 1);
/// The emitter of BenchmarkMeasurements.
Vec4 BenchmarkEmitter();

/// Position of the trajectory at time t_s (linear interpolation, clamped to the ends).
Vec3 PositionAt(const Trajectory& trajectory, double t_s);

}  // namespace meshsense::estimation
