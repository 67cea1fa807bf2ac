// meshsense-node: the services of one node (an aircraft, the ground station) as children of one
// process, each restarted when it exits, as systemd's units would be (docs/containers.md, "One
// container per node"). For a container that is a whole node; on a computer with systemd the
// units run the services instead (docs/deployment.md).
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "common/process/supervisor.h"
#include "common/util/config.h"
#include "common/util/log.h"
#include "node_core.h"

namespace {

// The directory this program was started from, where `cmake --install` puts every service.
std::string OwnDirectory() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? "" : exe.parent_path().string();
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace meshsense;
  CLI::App app{"the services of one node, each restarted when it exits (one container per node)",
               "meshsense-node"};
  node::NodeOptions options;
  std::string services;
  bool dry_run = false;
  app.add_option("--config", options.config_path, "the node's configuration file")->required();
  app.add_option("--node-id", options.node_id, "passed to every service (default: the file's)");
  app.add_option("--services", services,
                 "comma-separated services to run (default: node.services, or every service "
                 "with a section in the file)");
  app.add_option("--bin-dir", options.bin_dir,
                 "where meshsense-<service> is (default: this program's directory)");
  app.add_flag("--dry-run", dry_run, "print the services' command lines and exit");
  CLI11_PARSE(app, argc, argv);
  options.services = SplitList(services);
  if (options.bin_dir.empty()) options.bin_dir = OwnDirectory();

  node::NodePlan plan;
  uint32_t node_id = 0;
  try {
    const Config config = Config::Load(options.config_path);
    node_id = options.node_id >= 0 ? static_cast<uint32_t>(options.node_id)
                                   : config.Get<uint32_t>("node_id", 0);
    SetupLogging("node", node_id,
                 config.GetChoice("log_level", "info",
                                  {"trace", "debug", "info", "warn", "error", "critical", "off"}));
    plan = node::PlanNode(config, options);
  } catch (const ConfigError& e) {
    std::cerr << "meshsense-node: " << e.what() << std::endl;
    return 2;
  } catch (const std::invalid_argument& e) {  // --services names what meshsense-node cannot run
    std::cerr << "meshsense-node: " << e.what() << std::endl;
    return 2;
  }
  if (dry_run) {
    for (const auto& p : plan.processes) {
      for (size_t i = 0; i < p.argv.size(); ++i) std::cout << (i ? " " : "") << p.argv[i];
      std::cout << "\n";
    }
    return 0;
  }

  // SIGTERM/SIGINT are taken synchronously (the children get an empty mask when they start).
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGHUP);
  sigprocmask(SIG_BLOCK, &stop, nullptr);

  process::Supervisor sup("");  // the children write to this process's stdout and stderr
  sup.on_exit = [](const std::string& name, int code) {
    spdlog::warn("meshsense-{} exited with status {}", name, code);
  };
  try {
    for (const auto& p : plan.processes) sup.Start(p);
  } catch (const std::exception& e) {
    spdlog::error("cannot start the node's services: {}", e.what());
    return 1;
  }
  spdlog::info("node {}: running {} services ({})", node_id, plan.processes.size(), [&] {
    std::string s;
    for (const auto& n : plan.services) s += (s.empty() ? "" : ", ") + n;
    return s;
  }());
  for (;;) {
    timespec tick{0, 100'000'000};  // supervision period: exits are reaped within 0.1 s
    const int sig = sigtimedwait(&stop, nullptr, &tick);
    if (sig > 0) {
      spdlog::info("signal {}: stopping the node's services", sig);
      const int killed = sup.StopAll(plan.stop_grace_s);
      if (killed > 0) spdlog::warn("{} services had to be killed", killed);
      return 0;
    }
    sup.Poll();
  }
}
