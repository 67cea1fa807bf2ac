// libFuzzer target: MeasurementBatch samples (docs/fuzzing.md, "DDS samples"). Each record of the
// input is deserialised with the generated PubSubType, as a DataReader does, and handed to the
// fusion core (backfill answers). Besides the sanitizers: what fusion holds never shrinks; every
// backfill request it then makes passes validation.
#include <spdlog/spdlog.h>

#include "meshsense/msg/measurementPubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::MeasurementBatchPubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    msg::MeasurementBatch b;
    b.vehicle_id(1);
    b.stamp_ns(kT0);
    b.request_id(1);
    for (uint64_t s = 1; s <= 24; ++s) b.samples().push_back(GoodSample(s, kT0 - kS));
    Records r;
    r.Add<P>(kOpTick, b);
    b.chunk(1);
    b.last(true);
    b.samples().clear();
    for (uint64_t s = 40; s <= 50; ++s) b.samples().push_back(GoodSample(s, kT0 - kS));
    r.Add<P>(kOpTick | 2, b).Write(dir + "two_chunks");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Fusion fusion;
  const Clocks c = ForEachTimed<P, msg::MeasurementBatch>(data, size,
                                                          [&](const msg::MeasurementBatch* b,
                                                              const Clocks& t, bool tick) {
                                                            fusion.Step(b ? [&] { fusion.core->OnBatch(*b, t.now, t.steady); } : std::function<void()>(),
                    t, tick);
                                                          });
  fusion.Tick(c.now, c.steady + kS);
  return 0;
}
