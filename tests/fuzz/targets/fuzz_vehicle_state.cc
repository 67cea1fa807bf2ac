// libFuzzer target: VehicleState samples (docs/fuzzing.md, "DDS samples"). Each record of the input
// is deserialised with the generated PubSubType, as a DataReader does, and handed to the planner
// (its own state and a peer's), ingest (the pose history its measurements are stamped from) and the
// ground link monitor. Besides the sanitizers: a measurement ingest flags as posed has a finite
// pose; delivery ratios stay in [0, 1].
#include <spdlog/spdlog.h>

#include "meshsense/msg/vehiclePubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::VehicleStatePubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    Records()
        .Add<P>(kOpTick, GoodState(1, kT0, 100))
        .Add<P>(kOpTick | 1, GoodState(1, kT0 + kS / 10, 102))
        .Add<P>(kOpTick | 1, GoodState(2, kT0 + kS / 5, 300))
        .Write(dir + "two_vehicles");
    msg::VehicleState s = GoodState(1, kT0 + 30 * kS, 100);
    Records().Add<P>(kOpTick, s).Write(dir + "future_stamp");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Planner planner;
  Ingest ingest;
  Linkmon linkmon(1);
  uint32_t hb = 0;
  std::vector<msg::RssiMeasurement> out;
  const Clocks c = ForEachTimed<P, msg::VehicleState>(
      data, size, [&](const msg::VehicleState* s, const Clocks& t, bool tick) {
        if (s) {
          planner.in.OnVehicleState(*s, t.now);
          ingest.core->OnVehicleState(*s, t.now);
          linkmon.core.OnVehicleState(*s, t.now);
        }
        if (!tick) return;
        planner.Tick(t.now);
        const std::string line = "1,120\n";
        ingest.core->OnBytes(line.data(), line.size(), t.now, &out);
        for (const auto& m : out)
          if (m.sample().flags() & ingest::kFlagPoseValid)
            Check(std::isfinite(m.sample().pose().x_m()) && std::isfinite(m.sample().pose().z_m()));
        linkmon.core.OnHeartbeat(GoodHeartbeat(2, ++hb, t.now), t.now);
        linkmon.Tick(t.now);
      });
  planner.NextEpoch(c);
  return 0;
}
