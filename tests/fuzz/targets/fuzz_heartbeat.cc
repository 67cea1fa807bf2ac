// libFuzzer target: Heartbeat samples (docs/fuzzing.md, "DDS samples"). Each record of the input is
// deserialised with the generated PubSubType, as a DataReader does, and handed to the fusion core
// (a vehicle's link is up) and the ground link monitor (per-link delivery, link-fit observations).
// Besides the sanitizers: delivery ratios stay in [0, 1]; every backfill request fusion makes
// passes validation.
#include <spdlog/spdlog.h>

#include "meshsense/msg/meshPubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::HeartbeatPubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    Records()
        .Add<P>(kOpTick, GoodHeartbeat(1, 1, kT0))
        .Add<P>(kOpTick | 10, GoodHeartbeat(1, 2, kT0 + kS))
        .Add<P>(kOpTick | 10, GoodHeartbeat(2, 7, kT0 + 2 * kS))
        .Add<P>(kOpTick | 10, GoodHeartbeat(1, 9, kT0 + 3 * kS))
        .Write(dir + "two_senders_with_gap");
    Records()
        .Add<P>(kOpTick, GoodHeartbeat(1, 4'000'000'000u, kT0))
        .Add<P>(kOpTick, GoodHeartbeat(1, 1, kT0))
        .Write(dir + "restart");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Fusion fusion;
  Linkmon linkmon(0);
  ForEachTimed<P, msg::Heartbeat>(
      data, size, [&](const msg::Heartbeat* h, const Clocks& t, bool tick) {
        if (h) linkmon.core.OnHeartbeat(*h, t.now);
        fusion.Step(
            h ? [&] { fusion.core->OnHeartbeat(*h, t.now, t.steady); } : std::function<void()>(), t,
            tick);
        if (tick) linkmon.Tick(t.now);
      });
  return 0;
}
