#include "services/sim/world.h"

#include <cmath>

#include "common/models/rssi.h"

namespace meshsense::sim {

uint64_t MixSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

World::World(const Scenario& scenario, int64_t start_ns)
    : scenario_(scenario),
      start_ns_(start_ns),
      now_ns_(start_ns),
      dt_ns_(static_cast<int64_t>(std::llround(scenario.physics_dt_s * 1e9))) {
  for (const auto& a : scenario_.aircraft) {
    autopilots_.push_back(std::make_unique<EmulatedAutopilot>(
        a.airframe, scenario_.autopilot, models::Pose2{a.x_m, a.y_m, a.psi_rad}, a.altitude_m,
        a.initial_mode, start_ns));
    noise_rng_.emplace_back(MixSeed(scenario_.seed, 1000 + a.id));
  }
  lines_.resize(autopilots_.size());
  produced_.assign(autopilots_.size(), 0);
  // Beacons start at a random phase within their period (emitters are not synchronised).
  std::mt19937_64 phase(MixSeed(scenario_.seed, 7));
  for (const auto& e : scenario_.emitters) {
    const double period = 1.0 / e.beacon_hz;
    std::uniform_real_distribution<double> u(0.0, period);
    next_beacon_ns_.push_back(start_ns + static_cast<int64_t>(std::llround(u(phase) * 1e9)));
  }
}

std::string World::Beacon(const EmitterSpec& e, size_t i, double* dbm_out) {
  const auto& ap = *autopilots_[i];
  const Eigen::Vector3d s(ap.pose().x_m, ap.pose().y_m, ap.altitude_m());
  const Eigen::Vector3d p(e.x_m, e.y_m, e.z_m);
  const double r = std::max((s - p).norm(), models::kMinRangeM);
  if (r > scenario_.listen_radius_m) return "";
  std::normal_distribution<double> noise(0.0, scenario_.sigma_db);
  const double dbm = e.kappa - 10.0 * e.alpha * std::log10(r) +
                     (scenario_.sigma_db > 0 ? noise(noise_rng_[i]) : 0.0);
  if (dbm_out) *dbm_out = dbm;
  if (!e.wifi_mac.empty())
    return e.wifi_mac + "," + std::to_string(static_cast<int>(std::lround(dbm))) + "\r\n";
  return std::to_string(e.id) + "," + std::to_string(models::DbmToReceiverByte(dbm)) + "\r\n";
}

void World::Step() {
  const double dt = scenario_.physics_dt_s;
  now_ns_ += dt_ns_;
  for (auto& ap : autopilots_) ap->Step(dt, now_ns_);
  for (size_t k = 0; k < scenario_.emitters.size(); ++k) {
    const EmitterSpec& e = scenario_.emitters[k];
    const int64_t period = static_cast<int64_t>(std::llround(1e9 / e.beacon_hz));
    while (next_beacon_ns_[k] <= now_ns_) {
      for (size_t i = 0; i < autopilots_.size(); ++i) {
        std::string text = Beacon(e, i);
        if (text.empty()) continue;
        lines_[i].push_back({e.id, next_beacon_ns_[k], std::move(text)});
        ++produced_[i];
      }
      next_beacon_ns_[k] += period;
    }
  }
}

std::vector<ReceiverLine> World::TakeReceiverLines(size_t i) {
  std::vector<ReceiverLine> out;
  out.swap(lines_[i]);
  return out;
}

}  // namespace meshsense::sim
