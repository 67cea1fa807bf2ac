// libFuzzer target: the scenario loader (services/sim/scenario.h), as Scenario::Load reads a file:
// FromConfig on the parsed YAML, then Finish. A bad scenario must be a ConfigError; a scenario
// that loads must hold only values inside the documented ranges.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "services/sim/scenario.h"

using meshsense::Config;
using meshsense::ConfigError;
using meshsense::sim::Scenario;

namespace {
void Check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    const Config c = Config::FromString(yaml, "fuzz-scenario.yaml");
    const Scenario s = Scenario::FromConfig(c);
    c.Finish();
    Check(s.duration_s >= 0.1 && s.duration_s <= 1e6);
    Check(s.physics_dt_s >= 0.001 && s.physics_dt_s <= 0.1);
    Check(!s.aircraft.empty());
    for (const auto& a : s.aircraft)
      Check(a.id >= 1 && a.id <= 255 && std::isfinite(a.psi_rad) && a.udp_port >= 0 &&
            a.udp_port <= 65535 && (a.autopilot != "can" || a.id <= 31));
    for (const auto& e : s.emitters)
      Check(std::isfinite(e.x_m) && std::isfinite(e.y_m) && e.alpha >= 0.5 && e.beacon_hz > 0);
  } catch (const ConfigError&) {
  }
  return 0;
}
