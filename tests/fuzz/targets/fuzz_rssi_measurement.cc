// libFuzzer target: RssiMeasurement samples (docs/fuzzing.md, "DDS samples"). Each record of the
// input is deserialised with the generated PubSubType, as a DataReader does, and handed to the
// fusion core (live measurements: journal, live filter, gaps to backfill). Besides the sanitizers:
// what fusion holds never shrinks; every backfill request it makes passes validation.
#include <spdlog/spdlog.h>

#include "meshsense/msg/measurementPubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::RssiMeasurementPubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    Records r;
    for (uint64_t s = 1; s <= 12; ++s) {
      msg::RssiMeasurement m;
      m.vehicle_id(1 + s % 2);
      m.node_id(m.vehicle_id());
      m.sample(GoodSample(s == 6 ? 9 : s, kT0 + static_cast<int64_t>(s) * kS / 5));
      r.Add<P>(static_cast<uint8_t>(kOpTick | 2), m);
    }
    r.Write(dir + "two_vehicles_with_gap");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Fusion fusion;
  const Clocks c = ForEachTimed<P, msg::RssiMeasurement>(data, size,
                                                         [&](const msg::RssiMeasurement* m,
                                                             const Clocks& t, bool tick) {
                                                           fusion.Step(m ? [&] { fusion.core->OnMeasurement(*m, t.now, t.steady); } : std::function<void()>(),
                    t, tick);
                                                         });
  fusion.Tick(c.now, c.steady + kS);
  return 0;
}
