// libFuzzer target: Plan samples (docs/fuzzing.md, "DDS samples"). Each record of the input is
// deserialised with the generated PubSubType, as a DataReader does, and handed to the planner's
// inputs and core (vehicle 2, which extrapolates vehicle 1's plan) and the gateway core of vehicle
// 1 (which flies it). Besides the sanitizers: every setpoint finite and within the airframe's
// turn-rate limit, every plan the planner makes passes its peers' validation; a Plan is transient
// local, so whatever arrives here is also what a restarted planner or gateway is handed again.
#include <spdlog/spdlog.h>

#include "meshsense/msg/vehiclePubSubTypes.h"
#include "tests/fuzz/targets/consumers.h"

using namespace meshsense;
using namespace meshsense::fuzz;

namespace {
using P = msg::PlanPubSubType;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // rejects are logged (rate-limited); not while fuzzing
  MaybeWriteSeeds([](const std::string& dir) {
    const int64_t next = kT0 + 5 * kS;  // kT0 is the start of an epoch (5 s epochs)
    const uint32_t k = static_cast<uint32_t>(kT0 / (5 * kS));
    Records().Add<P>(kOpTick, GoodPlan(1, k + 1, next, 0.1)).Write(dir + "higher_priority");
    Records()
        .Add<P>(kOpTick, GoodPlan(1, k, kT0, 0.2))
        .Add<P>(kOpTick | 5, GoodPlan(1, k + 1, next, -0.2))
        .Add<P>(kOpTick | 15, GoodPlan(2, k + 1, next, 0.05))
        .Write(dir + "flown_then_replaced");
    msg::Plan bad = GoodPlan(1, k, kT0, 0.1);
    bad.dt_s(1e-10);
    Records().Add<P>(kOpTick, bad).Write(dir + "tiny_dt");
    bad.dt_s(1e12);
    Records().Add<P>(kOpTick, bad).Write(dir + "huge_dt");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Planner planner;
  Gateway gateway;
  Clocks c =
      ForEachTimed<P, msg::Plan>(data, size, [&](const msg::Plan* p, const Clocks& t, bool tick) {
        if (p) {
          planner.in.OnPlan(*p, t.now);
          gateway.core.OnPlan(*p, t.now);
        }
        if (tick) {
          planner.Tick(t.now);
          gateway.Tick(t.now);
        }
      });
  for (int i = 0; i < 12; ++i) {  // the next epoch: plan on what was received, fly it
    c.Advance(kS / 2);
    planner.Tick(c.now);
    gateway.Tick(c.now);
  }
  return 0;
}
