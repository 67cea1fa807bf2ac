// meshsense-sim: the world of a simulated mission (aircraft behind emulated autopilots, RF
// receivers, the sim clock) from a scenario file.

#include "common/service/service.h"
#include "services/sim/sim_node.h"

int main(int argc, char** argv) {
  static meshsense::sim::SimFlags flags;
  meshsense::ServiceSpec spec{
      "sim", "simulator: emulated autopilots and receivers, SimClock, truth log",
      [](CLI::App& app) {
        app.add_option("--scenario", flags.scenario, "scenario file (deploy/scenarios/*.yaml)");
        app.add_option("--speed", flags.speed, "sim seconds per wall second (default 1)")
            ->check(CLI::Range(0.01, 1000.0));
        app.add_option("--run-dir", flags.run_dir,
                       "where the autopilot/receiver endpoints and the truth log go");
        app.add_option("--duration", flags.duration_s, "sim seconds to run (default: scenario)")
            ->check(CLI::Range(0.1, 1e6));
        app.add_option("--seed", flags.seed, "noise seed (default: scenario)")
            ->check(CLI::Range(int64_t{0}, int64_t{1} << 62));
        app.add_option("--start-ns", flags.start_ns,
                       "sim time at start [ns since epoch] (default: now, whole seconds)");
        app.add_option("--truth-log", flags.truth_log,
                       "truth log path (default: RUN_DIR/truth.jsonl)");
        app.add_option(
            "--receivers-off-after", flags.receivers_off_after_s,
            "sim seconds after which the emulated receivers fall silent (default: never)");
        app.add_option(
            "--udp-host", flags.udp_host,
            "address the emulated UDP autopilots bind to, or a subnet a.b.c.d/n for this host's "
            "address in it (default 127.0.0.1)");
        app.add_option("--hold-until", flags.hold_until,
                       "hold the clock at the start until this file exists (default: no hold)");
      },
      true};
  return meshsense::ServiceMain(argc, argv, spec, [](meshsense::Service& s) {
    return std::make_unique<meshsense::sim::SimNode>(s, flags);
  });
}
