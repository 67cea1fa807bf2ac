// meshsense-mission: the main job (docs/contracts.md).
//   meshsense-mission run  SCENARIO.yaml --out DIR [--speed X] [--mesh netns|ideal] [--seed S]
//   meshsense-mission soak SCENARIO.yaml --out DIR --duration SECONDS [--faults
//   kill,partition,disconnect,discovery] [--seed S] [--discovery server|peers]
//   meshsense-mission discovery-traffic [--nodes N] [--participants P] [--discovery server|peers]

#include <iostream>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/util/config.h"
#include "discovery_traffic.h"
#include "mission.h"

int main(int argc, char** argv) {
  using meshsense::mission::MissionFlags;
  CLI::App app{"meshsense simulated missions: every service of every node as its own process",
               "meshsense-mission"};
  app.require_subcommand(1);
  MissionFlags run, soak;
  soak.soak = true;
  soak.speed = 1.0;  // a soak runs in real time (memory and restarts against the wall clock)
  std::string faults = "kill,partition";
  auto common = [](CLI::App* c, MissionFlags& f) {
    c->add_option("scenario", f.scenario, "scenario file (deploy/scenarios/*.yaml)")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("--out", f.out, "output directory (report, pictures, logs)")->required();
    c->add_option("--speed", f.speed, "sim seconds per wall second")->check(CLI::Range(0.1, 100.0));
    c->add_option("--mesh", f.mesh,
                  "netns: every node in its own network namespace with emulated links; "
                  "ideal: all on loopback, perfect links")
        ->check(CLI::IsMember({"netns", "ideal"}));
    c->add_option("--seed", f.seed, "seed of the sim's noise and the planners' optimisers");
    c->add_option("--discovery", f.discovery,
                  "with --mesh netns: server (Discovery Servers) or peers (unicast initial "
                  "peers); default: the scenario's mission.discovery")
        ->check(CLI::IsMember({"server", "peers"}));
    c->add_option("--security", f.security,
                  "DDS Security: on, off, or as the scenario's mission.security says")
        ->check(CLI::IsMember({"on", "off", "scenario"}));
    c->add_option("--console", f.console,
                  "run the ground-station console (meshsense-console) and serve it on ADDR of this "
                  "machine (default 127.0.0.1:8080)")
        ->expected(0, 1);
    c->add_option("--containers", f.containers,
                  "run every process in a podman container of its own from IMAGE (a local image: "
                  "deploy/containers/make-image); needs --mesh netns");
  };
  auto* r = app.add_subcommand("run", "run one mission and write report.json and pictures");
  common(r, run);
  r->add_option("--duration", run.duration_s, "sim seconds of flight (default: the scenario's)");
  run.record = true;
  r->add_flag("!--no-record", run.record, "do not record every topic to <out>/mission.mcap");
  auto* s = app.add_subcommand(
      "soak", "a long mission with faults injected on a seeded schedule; writes soak.json");
  common(s, soak);
  s->add_option("--duration", soak.duration_s, "sim seconds")
      ->required()
      ->check(CLI::Range(10.0, 1e6));
  s->add_option("--faults", faults, "comma-separated: kill, partition, disconnect, discovery");
  meshsense::mission::DiscoveryTrafficFlags dt;
  auto* d = app.add_subcommand("discovery-traffic",
                               "measure discovery traffic per node on the emulated mesh, unicast "
                               "peers or Discovery Servers (docs/deployment.md)");
  d->add_option("--nodes", dt.nodes, "nodes (network namespaces)")->check(CLI::Range(2, 64));
  d->add_option("--participants", dt.per_node, "DDS participants per node")
      ->check(CLI::Range(1, 64));
  d->add_option("--discovery", dt.mode, "server or peers")
      ->check(CLI::IsMember({"server", "peers"}));
  d->add_option("--startup", dt.startup_s, "start-up window [s]")->check(CLI::Range(5.0, 600.0));
  d->add_option("--steady", dt.steady_s, "steady-state window after it [s]")
      ->check(CLI::Range(5.0, 3600.0));
  d->add_option("--out", dt.out, "JSON result file");
  meshsense::mission::DiscoveryProbeFlags pf;
  auto* pr = app.add_subcommand("discovery-probe", "(internal) one node of discovery-traffic");
  pr->group("");
  pr->add_option("--node", pf.node)->required();
  pr->add_option("--ip", pf.ip)->required();
  pr->add_option("--participants", pf.participants);
  pr->add_option("--domain", pf.domain);
  pr->add_option("--peers", pf.peers)->delimiter(',');
  pr->add_option("--primary", pf.primary);
  pr->add_option("--backup", pf.backup);
  pr->add_option("--server-id", pf.server_id);
  pr->add_option("--status", pf.status);
  CLI11_PARSE(app, argc, argv);
  if (d->parsed() || pr->parsed()) {
    spdlog::set_pattern("[%H:%M:%S.%e] [mission] [%l] %v");
    try {
      return d->parsed() ? meshsense::mission::RunDiscoveryTraffic(dt)
                         : meshsense::mission::RunDiscoveryProbe(pf);
    } catch (const std::exception& e) {
      std::cerr << "meshsense-mission: error: " << e.what() << std::endl;
      return 1;
    }
  }
  MissionFlags f = r->parsed() ? run : soak;
  if ((r->parsed() ? r : s)->count("--console") > 0 && f.console.empty())
    f.console = "127.0.0.1:8080";
  f.seed_given = (r->parsed() ? r : s)->count("--seed") > 0;
  if (f.soak) {
    std::stringstream ss(faults);
    std::string x;
    while (std::getline(ss, x, ',')) {
      if (x.empty()) continue;
      if (x != "kill" && x != "partition" && x != "disconnect" && x != "discovery") {
        std::cerr << "meshsense-mission: unknown fault '" << x
                  << "' (kill, partition, disconnect, discovery)\n";
        return 2;
      }
      f.faults.push_back(x);
    }
  }
  spdlog::set_pattern("[%H:%M:%S.%e] [mission] [%l] %v");
  try {
    return meshsense::mission::RunMission(f);
  } catch (const meshsense::ConfigError& e) {
    std::cerr << "meshsense-mission: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "meshsense-mission: error: " << e.what() << std::endl;
    return 1;
  }
}
