// libFuzzer target: validation of incoming DDS samples at the fusion centre. The input drives a
// real FusionCore (services/fusion/fusion_core.h) with msg::RssiSample values whose every field
// comes from the fuzzer (any seq, stamp, emitter id, NaN/inf/huge RSSI and pose, any flags, any
// vehicle), mixed with backfill chunks, heartbeats, the periodic Due* calls, flushes and restarts
// from the journal. Besides the sanitizers it checks: what is held never shrinks, a restart
// replays exactly what was held, and the delivery counts add up.
#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "services/fusion/fusion_core.h"

using meshsense::Health;
using meshsense::fusion::BatchJob;
using meshsense::fusion::FusionCore;
using meshsense::fusion::FusionOptions;
using meshsense::fusion::Source;
namespace msg = meshsense::msg;

namespace {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kT0 = 1'700'000'000 * kS;

std::string g_journal;

void Check(bool ok) {
  if (!ok) std::abort();
}

template <class T>
T Bits(FuzzedDataProvider& in) {
  using U = std::conditional_t<sizeof(T) == 8, uint64_t, uint32_t>;
  const U u = in.ConsumeIntegral<U>();
  T v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

// A double that is sometimes plausible and sometimes any bit pattern (NaN, inf, denormal, huge).
double Coordinate(FuzzedDataProvider& in, double plausible) {
  return in.ConsumeBool() ? in.ConsumeFloatingPointInRange(-plausible, plausible)
                          : Bits<double>(in);
}

msg::RssiSample Sample(FuzzedDataProvider& in, uint64_t highest, int64_t now_ns) {
  msg::RssiSample s;
  s.seq(in.ConsumeBool() ? in.ConsumeIntegralInRange<uint64_t>(0, highest + 40)
                         : in.ConsumeIntegral<uint64_t>());
  s.stamp_ns(in.ConsumeBool() ? now_ns + in.ConsumeIntegralInRange<int64_t>(-30 * kS, 10 * kS)
                              : in.ConsumeIntegral<int64_t>());
  s.emitter_id(in.ConsumeBool() ? in.ConsumeIntegralInRange<uint32_t>(0, 8)
                                : in.ConsumeIntegral<uint32_t>());
  s.rssi_dbm(in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(-160.0f, 40.0f)
                              : Bits<float>(in));
  s.pose().x_m(Coordinate(in, 2e5));
  s.pose().y_m(Coordinate(in, 2e5));
  s.pose().z_m(Coordinate(in, 2e4));
  s.pose().psi_rad(in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(-7.0f, 7.0f)
                                    : Bits<float>(in));
  s.flags(in.ConsumeIntegral<uint8_t>());
  return s;
}

FusionOptions Options(FuzzedDataProvider& in) {
  FusionOptions o;
  o.journal.path = g_journal;
  o.journal.sync_interval_s = 3600;  // no background fdatasync while fuzzing
  if (in.ConsumeBool()) o.emitters = {1, 2, 5};
  if (in.ConsumeBool()) o.vehicles = {1, 2};
  o.max_emitters = in.ConsumeIntegralInRange<size_t>(1, 8);
  if (in.ConsumeBool()) o.live_filter = FusionOptions::LiveFilter::kSingle;
  o.max_seq_jump = in.ConsumeBool() ? 1000 : o.max_seq_jump;
  // Half the time a smaller listening disc (fewer Gaussian-sum components): the same code, more
  // executions per second.
  o.gaussian_sum.listen_radius_m = in.ConsumeBool() ? 800.0 : 150.0;
  return o;
}

void CheckDeliveries(const FusionCore& c) {
  uint64_t missing = 0;
  for (const FusionCore::Delivery& d : c.Deliveries()) {
    Check(d.held <= d.highest_seq && d.missing <= d.highest_seq);
    Check(d.live + d.late <= d.held);
    missing += d.missing;
  }
  Check(missing == c.missing());
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  // The journal fdatasyncs when a core closes: on tmpfs that costs nothing (on disk it cuts the
  // rate of executions several times). One file per process, removed after every input.
  const char* tmp = std::getenv("TMPDIR");
  const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (tmp && *tmp ? tmp : "/tmp");
  g_journal = dir + "/meshsense-fuzz-fusion-" + std::to_string(getpid()) + ".journal";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  unlink(g_journal.c_str());
  const FusionOptions options = Options(in);
  auto health = std::make_unique<Health>();
  auto core = std::make_unique<FusionCore>(options, *health);
  int64_t now = kT0, steady = kS;
  uint64_t held = 0;
  std::vector<msg::TargetEstimate> estimates;
  std::vector<msg::BackfillRequest> requests;
  std::vector<BatchJob> jobs;
  for (int step = 0; step < 200 && in.remaining_bytes() > 0; ++step) {
    const int64_t dt = in.ConsumeIntegralInRange<int64_t>(0, 3 * kS);
    now += dt;
    steady += dt;
    const uint32_t vehicle = in.ConsumeBool() ? in.ConsumeIntegralInRange<uint32_t>(0, 3)
                                              : in.ConsumeIntegral<uint32_t>();
    switch (in.ConsumeIntegralInRange(0, 7)) {
      case 0:
      case 1: {
        const auto* seqs = core->seqs(vehicle);
        const msg::RssiSample s = Sample(in, seqs ? seqs->highest() : 0, now);
        core->Add(vehicle, s, in.ConsumeBool() ? Source::kLive : Source::kBackfill, now, steady);
        break;
      }
      case 2:
        core->OnBatchChunk(vehicle, in.ConsumeIntegralInRange<uint32_t>(0, 4), in.ConsumeBool(),
                           steady);
        break;
      case 3:
        core->OnVehicleHeard(vehicle, steady);
        break;
      case 4:
        estimates.clear();
        requests.clear();
        core->DueEstimates(steady, kS / 10, &estimates);
        core->DueRequests(now, steady, &requests);
        for (const auto& r : requests) Check(r.missing().size() <= 32);
        break;
      case 5:
        jobs.clear();
        core->DueBatchJobs(steady, in.ConsumeBool(), kS, &jobs);
        for (const BatchJob& j : jobs)
          if (in.ConsumeBool()) core->BatchDone(j.emitter_id);
        break;
      case 6:
        core->FlushIfAbove(in.ConsumeIntegralInRange<size_t>(0, 4096));
        break;
      case 7: {
        // Restart: everything held was journalled, and the replay holds exactly that again.
        core->Flush();
        const uint64_t before = core->held(), missing = core->missing();
        core.reset();
        health = std::make_unique<Health>();
        core = std::make_unique<FusionCore>(options, *health);
        Check(core->held() == before && core->missing() == missing);
        Check(core->replayed() == before);
        break;
      }
    }
    Check(core->held() >= held);
    held = core->held();
    CheckDeliveries(*core);
  }
  core.reset();
  unlink(g_journal.c_str());
  return 0;
}
