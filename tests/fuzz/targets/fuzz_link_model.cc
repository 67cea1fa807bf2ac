// libFuzzer target: LinkModel samples (docs/fuzzing.md, "DDS samples"). Each record of the input is
// deserialised with the generated PubSubType, as a DataReader does, and handed to the planner's
// inputs and core (the link model its utility weights measurements by). Besides the sanitizers:
// every plan made is finite and passes its peers' validation.
#include <spdlog/spdlog.h>

#include "meshsense/msg/meshPubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::LinkModelPubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    msg::LinkModel m;
    m.stamp_ns(kT0);
    m.center_m(461);
    m.width_m(195);
    m.offset(0.085);
    m.source(msg::LINK_FITTED);
    m.observations(500);
    Records().Add<P>(kOpTick, m).Write(dir + "fitted");
    m.width_m(1e-300);
    Records().Add<P>(kOpTick, m).Write(dir + "tiny_width");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Planner planner;
  planner.in.OnEstimate(GoodEstimate(1, kT0, false), kT0);
  const Clocks c = ForEachTimed<P, msg::LinkModel>(
      data, size, [&](const msg::LinkModel* m, const Clocks& t, bool tick) {
        if (m) planner.in.OnLinkModel(*m, t.now);
        if (tick) planner.Tick(t.now);
      });
  planner.NextEpoch(c);
  return 0;
}
