#pragma once
// The launcher's view of a running mission over DDS: the truth (SimTruth), estimates, plans,
// health counters and link status, recorded as time series for the report. Listener callbacks
// only copy samples under a mutex; everything else runs on the launcher's thread.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common/dds/endpoint.h"
#include "common/util/instance.h"

namespace meshsense::mission {

struct TruthSample {
  int64_t t_ns;
  double x, y, z, psi;
  int mode;
};

struct EstimateSample {
  int64_t t_ns;  ///< sim time when the launcher received it
  int64_t stamp_ns;
  bool batch;
  Eigen::Vector4d mean;
  Eigen::Matrix4d cov;
  uint64_t measurements;
};

struct LinkSample {
  int64_t t_ns;
  double delivery;
  double distance_m;
};

struct DeliverySample {
  uint64_t highest_seq = 0, held = 0, live = 0, late = 0, missing = 0;
  uint64_t no_pose = 0, invalid = 0, lost_at_source = 0;
};

struct PlanSample {
  int64_t t_ns;
  uint32_t epoch;
  uint32_t priority;
  double utility;
  double planning_time_s;
  bool extrapolated;
};

/// Resident memory of one service after warm-up: the first value and the largest, and the least
/// squares slope of the longest-running process instance's samples after its own first 10 minutes
/// (a restart starts a new instance, whose memory starts low again; the slope of one process is
/// what a leak shows as).
struct MemoryStats {
  uint64_t first = 0, max = 0;
  double slope_mb_per_h = 0;  ///< of the longest instance, after warm-up
  double span_h = 0;          ///< how long that instance ran after warm-up [h]
  int samples = 0;
};

class Observer {
 public:
  explicit Observer(dds::Participant& p);
  ~Observer();

  /// Latest SimClock time seen (0 before the first).
  int64_t sim_now_ns() const;
  bool sim_running() const;

  /// Snapshots (copies) of what arrived so far.
  std::map<uint32_t, std::vector<TruthSample>> Truth() const;
  std::map<uint32_t, std::vector<EstimateSample>> Estimates() const;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<LinkSample>> Links() const;  ///< (from, to)
  std::map<uint32_t, std::vector<PlanSample>> Plans() const;
  /// Latest counters per (node, service).
  std::map<std::pair<uint32_t, std::string>, std::map<std::string, uint64_t>> Health() const;
  /// Resident memory per (node, service) after `after_ns` of sim time (see MemoryStats).
  std::map<std::pair<uint32_t, std::string>, MemoryStats> Memory(int64_t after_ns) const;
  /// Fusion's batch solve time [us] (its `batch_solve_us` gauge: the slowest solve of each
  /// health period) over sim time, per fusion node.
  std::map<uint32_t, std::vector<std::pair<int64_t, uint64_t>>> SolveTimes() const;
  /// The fusion center's latest per-vehicle delivery.
  std::map<uint32_t, DeliverySample> Deliveries() const;
  /// Latest truth position of every aircraft.
  std::map<uint32_t, Eigen::Vector3d> LatestPositions() const;
  /// Counter value of the service's current process (0 if absent): for gauges and for counters
  /// a restart does not reset.
  uint64_t Counter(uint32_t node, const std::string& service, const std::string& name) const;
  /// How many process instances of the service have reported health so far (a restart adds one).
  uint32_t Instances(uint32_t node, const std::string& service) const;
  /// Sum over every process the service has had (a counter that starts at 0 in each process).
  uint64_t CounterTotal(uint32_t node, const std::string& service, const std::string& name) const;

 private:
  mutable std::mutex mutex_;
  int64_t sim_ns_ = 0;
  bool running_ = false;
  std::map<uint32_t, std::vector<TruthSample>> truth_;
  std::map<uint32_t, std::vector<EstimateSample>> estimates_;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<LinkSample>> links_;
  std::map<uint32_t, std::vector<PlanSample>> plans_;
  std::map<std::pair<uint32_t, std::string>, std::map<std::string, uint64_t>> health_;
  struct RssSample {
    int64_t t_ns;
    uint64_t bytes;
    uint32_t instance;
  };
  std::map<std::pair<uint32_t, std::string>, std::vector<RssSample>> rss_;
  std::map<uint32_t, std::vector<std::pair<int64_t, uint64_t>>> solve_us_;
  /// Counters per process instance (see instance_), for totals across restarts.
  std::map<std::pair<uint32_t, std::string>, std::map<uint32_t, std::map<std::string, uint64_t>>>
      by_pid_;
  std::map<std::pair<uint32_t, std::string>, InstanceCount> instance_;

  dds::Reader<msg::SimClock> clock_;
  dds::Reader<msg::VehicleState> truth_reader_;
  dds::Reader<msg::TargetEstimate> estimates_reader_;
  dds::Reader<msg::LinkStatus> links_reader_;
  dds::Reader<msg::Plan> plans_reader_;
  dds::Reader<msg::ServiceHealth> health_reader_;
  dds::Reader<msg::DeliveryReport> delivery_reader_;
  std::map<uint32_t, DeliverySample> deliveries_;
};

}  // namespace meshsense::mission
