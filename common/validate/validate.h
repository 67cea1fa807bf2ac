#pragma once
/// Validation of every DDS input, one function per topic type (docs/topics.md, "Validation").
/// Pure functions over the generated message structs (which need only Fast CDR's header-only
/// string type, no DDS): ranges, finiteness, stamps within a window of the receiver's clock, ids
/// known to the mission. Every consumer (planner, gateway, fusion, linkmon, ingest) runs the
/// check of a type before it looks at a sample of it, counts a failure under the returned
/// counter name (`rejected_<type>_<reason>`) and drops the sample.

#include <cstdint>
#include <string>
#include <vector>

#include "meshsense/msg/estimate.h"
#include "meshsense/msg/measurement.h"
#include "meshsense/msg/mesh.h"
#include "meshsense/msg/vehicle.h"

namespace meshsense::validate {

/// What the mission allows. The defaults are physical limits of small fixed-wing aircraft over
/// a local frame of +-100 km; `vehicles` comes from the config's top-level `vehicles:` list.
struct Limits {
  /// Vehicle ids of the mission (aircraft n >= 1); empty: any id in [1, max_vehicle_id].
  std::vector<uint32_t> vehicles;
  uint32_t max_vehicle_id = 254;
  /// Local frame.
  double max_abs_xy_m = 100e3;
  double min_z_m = -100, max_z_m = 10e3;
  double max_speed_mps = 150;
  double max_turn_rate_rps = 3.0;  ///< any airframe (the gateway applies its own airframe's limit)
  double max_abs_angle_rad = 100;  ///< headings and rolls (unwrapped angles allowed up to this)
  /// Stamps: no later than the receiver's clock + max_future_s, no older than the type's age.
  double max_future_s = 5.0;
  double max_state_age_s = 120;       ///< VehicleState
  double max_plan_age_s = 3600;       ///< Plan start_ns (a plan replayed after a restart)
  double max_plan_lead_s = 600;       ///< Plan start_ns ahead of the clock
  double max_estimate_age_s = 86400;  ///< TargetEstimate (stamp of its newest measurement)
  double max_message_age_s = 3600;    ///< Heartbeat, LinkModel, BackfillRequest, MeasurementBatch
  /// Plans.
  double min_plan_dt_s = 0.01, max_plan_dt_s = 60;
  double max_plan_horizon_s = 600;  ///< dt_s x steps
  /// Backfill: seqs a request may span in all, and the highest seq that makes sense.
  uint64_t max_backfill_span = 1'000'000;
  uint64_t max_seq = uint64_t{1} << 48;
  /// Estimates: largest variance of any state entry (units of mean squared).
  double max_variance = 1e12;
  /// Link model.
  double max_link_m = 1e6;
  /// RSSI samples.
  double min_rssi_dbm = -150, max_rssi_dbm = 30;

  bool KnownVehicle(uint32_t id) const;
};

/// A failed check: `counter` is the ServiceHealth counter to increment, `detail` says why (for the
/// rate-limited log). Empty counter: the sample passed.
struct Problem {
  std::string counter;
  std::string detail;
  explicit operator bool() const { return !counter.empty(); }
};

/// `now_ns` is the receiver's clock [ns since epoch]; <= 0 (a simulated clock that is not valid
/// yet) skips the stamp window.
Problem Check(const msg::Plan& m, const Limits& l, int64_t now_ns);
Problem Check(const msg::VehicleState& m, const Limits& l, int64_t now_ns);
Problem Check(const msg::TargetEstimate& m, const Limits& l, int64_t now_ns);
Problem Check(const msg::LinkModel& m, const Limits& l, int64_t now_ns);
Problem Check(const msg::BackfillRequest& m, const Limits& l, int64_t now_ns);
Problem Check(const msg::Heartbeat& m, const Limits& l, int64_t now_ns);
/// The batch's header (vehicle, stamp, sizes). Its samples are judged one by one like live ones
/// (CheckSample): a bad sample is held but not fused, so its seq is not asked for again.
Problem Check(const msg::MeasurementBatch& m, const Limits& l, int64_t now_ns);
/// A live measurement's header (vehicle); its sample goes through CheckSample.
Problem Check(const msg::RssiMeasurement& m, const Limits& l, int64_t now_ns);

/// Content of one RssiSample (live or backfill), the reasons fusion holds a sample without fusing
/// it: "bad_rssi" (non-finite or outside [min_rssi, max_rssi]), "bad_stamp" (<= 0 or later than
/// now + max_future_s), "bad_pose" (non-finite or outside the frame; only when the pose-valid flag
/// is set). Empty: usable.
const char* CheckSample(const msg::RssiSample& s, const Limits& l, int64_t now_ns);

/// True when the 4x4 row-major matrix is finite, symmetric (to a relative 1e-6), positive
/// semi-definite (to a relative 1e-9) and no variance exceeds max_variance.
bool ValidCovariance(const double* c16, double max_variance);

}  // namespace meshsense::validate
