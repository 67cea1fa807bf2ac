// libFuzzer target: TargetEstimate samples (docs/fuzzing.md, "DDS samples"). Each record of the
// input is deserialised with the generated PubSubType, as a DataReader does, and handed to the
// planner's inputs and core (targets it plans for). Besides the sanitizers: every plan made is
// finite and passes its peers' validation.
#include <spdlog/spdlog.h>

#include "meshsense/msg/estimatePubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::TargetEstimatePubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    Records()
        .Add<P>(kOpTick, GoodEstimate(1, kT0 - kS, false))
        .Add<P>(kOpTick | 3, GoodEstimate(1, kT0 - 2 * kS, true))
        .Add<P>(kOpTick | 3, GoodEstimate(4, kT0, false))
        .Write(dir + "ukf_and_batch");
    msg::TargetEstimate e = GoodEstimate(1, kT0, false);
    e.covariance()[1] = 1e6;  // indefinite
    Records().Add<P>(kOpTick, e).Write(dir + "indefinite");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Planner planner;
  const Clocks c = ForEachTimed<P, msg::TargetEstimate>(
      data, size, [&](const msg::TargetEstimate* e, const Clocks& t, bool tick) {
        if (e) planner.in.OnEstimate(*e, t.now);
        if (tick) planner.Tick(t.now);
      });
  planner.NextEpoch(c);
  return 0;
}
