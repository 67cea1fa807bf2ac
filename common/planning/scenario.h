#pragma once
/// The planning problem of one epoch (thesis ch. 2.1, 3.1; docs/models.md "Information utility"):
/// the vehicles' start states in priority order, the targets' current fused estimates, the sensing
/// and communication models and the horizon. Frames: x North, y East, z Up [m]; heading from North
/// towards East [rad]; turn rates [rad/s].

#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/models/bearing.h"
#include "common/models/link.h"
#include "common/models/unicycle.h"

namespace meshsense::planning {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;

/// Fixed capacities of the planning inner loop (no allocation while evaluating).
inline constexpr int kMaxVehicles = 16;
inline constexpr int kMaxTargets = 64;
inline constexpr int kMaxSteps = 64;

/// How measurements reach the fusion center: always (perfect), over one link to the base
/// (direct, eq. 2.14) or over the best multi-hop route through any listed vehicle (eq. 2.17-2.18).
enum class Comm { kPerfect, kDirect, kMultihop };
const char* CommName(Comm c);
/// "perfect", "direct", "multihop"; false on anything else.
bool ParseComm(const std::string& name, Comm* out);

/// RSSI of a stationary emitter ([x, y, kappa, alpha]) or bearing to a constant-velocity target
/// ([x, y, vx, vy]).
enum class Sensor { kRssi, kBearing };

/// A vehicle at the start of the horizon (s_0) and its airframe.
struct VehicleState {
  double x_m = 0;
  double y_m = 0;
  double z_m = 100;  ///< altitude above ground, held constant
  double psi_rad = 0;
  double v0_mps = 18.0;
  double omega_max_rps = 18.0 * models::kDegToRad;
};

/// A target's current fused estimate (mean mu_0, covariance P_0).
struct TargetPrior {
  Sensor sensor = Sensor::kRssi;
  Vec4 mean = Vec4::Zero();
  Mat4 cov = Mat4::Identity();
};

struct Scenario {
  Comm comm = Comm::kDirect;
  models::LinkModel link = models::LinkModel::Thesis();
  Vec3 base = Vec3(0, 0, 2);  ///< fusion center antenna
  double dt_s = 1.0;
  int steps = 10;  ///< horizon T
  double rssi_sigma_db = 2.9;
  /// RSSI random-walk process noise per step (diagonal of Q).
  Vec4 rssi_q_diag = Vec4(1e-2, 1e-2, 5e-10, 5e-9);
  double bearing_sigma_rad = models::kBearingSigmaRad;
  /// The sensor's own position error [m] seen in the bearing: the bearing variance becomes
  /// sigma^2 + (bearing_sensor_sigma_m / r)^2 at 2-D range r. 0 (docs/models.md) keeps the pure
  /// angular model, whose information grows as 1/r^2 without bound when a sample falls right over a
  /// target.
  double bearing_sensor_sigma_m = 0.0;
  /// Constant-velocity process noise per step (1 m, 0.1 m/s, thesis 2.2.2.2).
  Mat4 bearing_q = models::CvProcessNoise();
  /// Measurements each vehicle takes of each target per step, all at s_t (information weight;
  /// 1 in the thesis's chapter-3 utility, 5 for the 5 Hz beacons at a 1 s step).
  double measurements_per_step = 1.0;
  /// RSSI listening radius [m] (3-D range): no measurement, hence no information, beyond it
  /// (docs/models.md: 800 m for the receivers). 0: unlimited, as in chapter 3's utility.
  double listen_radius_m = 0.0;
  std::vector<VehicleState> vehicles;  ///< priority order
  std::vector<TargetPrior> targets;
  /// Where each vehicle should head beyond the horizon (planning/roles.h), indexed like
  /// `vehicles`; the optimiser's pull (GaOptions::approach_weight) draws a vehicle's plan end
  /// towards its goal. Empty: towards the nearest target still unknown (ApproachGoals).
  std::vector<Eigen::Vector2d> goals;
  /// The pull towards each goal [nats per km]; empty: GaOptions::approach_weight for all.
  std::vector<double> goal_pull;
};

/// Empty when the scenario can be planned, else one line saying what is wrong (non-finite
/// numbers, covariance not symmetric positive definite, no vehicles, capacities exceeded...).
std::string Validate(const Scenario& s);

/// One turn-rate sequence u_1..u_T per vehicle [rad/s].
using Plan = std::vector<std::vector<double>>;

/// Positions s_1..s_T (the end of each step) of a vehicle flying u[0..steps-1], exact unicycle.
void Rollout(const VehicleState& v, const double* u, int steps, double dt_s, Vec3* out);
/// The vehicle's state after flying u[0..steps-1].
VehicleState Advance(const VehicleState& v, const double* u, int steps, double dt_s);

/// The mean mu_t of a target t steps ahead (stationary emitters stay at mu_0).
Vec4 PredictMean(const Scenario& s, const TargetPrior& target, int t);

/// Variance of one measurement of `target` from `sensor` with the target at `mean`: RSSI
/// sigma_db^2; bearing sigma^2 + (bearing_sensor_sigma_m / r)^2.
double MeasurementVariance(const Scenario& s, const TargetPrior& target, const Vec4& mean,
                           const Vec3& sensor);
/// The Jacobian row H at the mean scaled by sqrt(measurements_per_step / R): its outer product is
/// one step's information H^T R^-1 H from one vehicle.
Vec4 ScaledRow(const Scenario& s, const TargetPrior& target, const Vec4& mean, const Vec3& sensor);

/// A plan of `steps` zeros (straight flight) for every vehicle.
Plan StraightPlan(const Scenario& s);

}  // namespace meshsense::planning
