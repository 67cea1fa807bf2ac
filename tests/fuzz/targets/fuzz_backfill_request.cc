// libFuzzer target: BackfillRequest samples (docs/fuzzing.md, "DDS samples"). Each record of the
// input is deserialised with the generated PubSubType, as a DataReader does, and handed to ingest's
// core (vehicle 1, 40 measurements journalled), which answers from its journal. Besides the
// sanitizers: every chunk holds at most 24 samples, all journalled seqs.
#include <spdlog/spdlog.h>

#include "meshsense/msg/measurementPubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::BackfillRequestPubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    msg::BackfillRequest r;
    r.vehicle_id(1);
    r.stamp_ns(kT0);
    r.request_id(1);
    msg::SeqRange a;
    a.first(3);
    a.last(9);
    r.missing().push_back(a);
    a.first(20);
    a.last(60);
    r.missing().push_back(a);
    Records().Add<P>(kOpTick, r).Write(dir + "two_ranges");
    r.request_id(2);
    r.missing().clear();
    r.highest_seen(30);
    r.include_newer(true);
    Records().Add<P>(kOpTick, r).Write(dir + "include_newer");
    r.request_id(3);
    a.first(1);
    a.last(5'000'000);
    r.missing().push_back(a);
    Records().Add<P>(kOpTick, r).Write(dir + "millions");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Ingest ingest;
  Clocks c = ForEachTimed<P, msg::BackfillRequest>(
      data, size, [&](const msg::BackfillRequest* r, const Clocks& t, bool tick) {
        if (r) ingest.core->OnBackfillRequest(*r, t.now);
        if (tick) ingest.Tick(t.now, t.steady);
      });
  ingest.Tick(c.now, c.steady + kS);
  return 0;
}
