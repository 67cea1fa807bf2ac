#pragma once
/// The truth of a simulated mission, stepped at a fixed physics dt: one EmulatedAutopilot per
/// aircraft and one emulated RF receiver per aircraft that hears every emitter's beacons within
/// the listening radius. Pure and deterministic for a seed: no I/O, no clocks.
///
/// Receiver lines (what the real receivers print on their serial port):
///   433 MHz emitters: "<emitter_id>,<rssi_byte>\r\n", byte = round((P + 123.1) / 0.51) clamped
///                     to 0..255 (the inverse of thesis eq. 4.1),
///   WiFi emitters:    "<mac>,<rssi_dbm>\r\n", integer dBm,
/// with P = kappa - 10 alpha log10(r) + N(0, sigma^2), r the 3-D range (docs/models.md).

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "services/sim/emulated_autopilot.h"
#include "services/sim/scenario.h"

namespace meshsense::sim {

struct ReceiverLine {
  uint32_t emitter_id;
  int64_t t_ns;  ///< beacon time
  std::string text;
};

class World {
 public:
  World(const Scenario& scenario, int64_t start_ns);

  /// Advances one physics step (scenario.physics_dt_s).
  void Step();
  int64_t now_ns() const { return now_ns_; }
  int64_t start_ns() const { return start_ns_; }
  double elapsed_s() const { return static_cast<double>(now_ns_ - start_ns_) * 1e-9; }
  const Scenario& scenario() const { return scenario_; }
  size_t aircraft_count() const { return autopilots_.size(); }
  EmulatedAutopilot& autopilot(size_t i) { return *autopilots_[i]; }
  const EmulatedAutopilot& autopilot(size_t i) const { return *autopilots_[i]; }
  /// Receiver lines aircraft i heard during the steps since the last call.
  std::vector<ReceiverLine> TakeReceiverLines(size_t i);
  /// Lines produced per aircraft so far.
  uint64_t lines_produced(size_t i) const { return produced_[i]; }

  /// The RSSI line one beacon produces at an aircraft (empty: out of range). Exposed for tests.
  std::string Beacon(const EmitterSpec& e, size_t aircraft, double* dbm = nullptr);

 private:
  Scenario scenario_;
  int64_t start_ns_, now_ns_;
  int64_t dt_ns_;
  std::vector<std::unique_ptr<EmulatedAutopilot>> autopilots_;
  std::vector<std::mt19937_64> noise_rng_;  // one stream per aircraft
  std::vector<int64_t> next_beacon_ns_;     // per emitter
  std::vector<std::vector<ReceiverLine>> lines_;
  std::vector<uint64_t> produced_;
};

/// SplitMix64: well-mixed seeds for independent streams.
uint64_t MixSeed(uint64_t seed, uint64_t stream);

}  // namespace meshsense::sim
