#include <iostream>
#include <memory>
#include <vector>

#include "lab.h"

namespace meshsense::lab {
namespace {

struct Pending {
  CommonFlags flags;
  std::function<nlohmann::json(const CommonFlags&)> run;
  CLI::App* command = nullptr;
};
std::vector<std::unique_ptr<Pending>>& Commands() {
  static std::vector<std::unique_ptr<Pending>> c;
  return c;
}

}  // namespace

CLI::App* AddCommand(CLI::App& app, const std::string& name, const std::string& description,
                     int default_runs, std::function<nlohmann::json(const CommonFlags&)> run) {
  auto p = std::make_unique<Pending>();
  p->flags.runs = default_runs;
  p->run = std::move(run);
  p->command = app.add_subcommand(name, description);
  p->command->add_option("--runs", p->flags.runs, "Monte Carlo runs")->check(CLI::Range(1, 100000));
  p->command->add_option("--seed", p->flags.seed, "random seed (same seed, same numbers)");
  p->command->add_flag("--json", p->flags.json, "print one JSON object on stdout");
  CLI::App* cmd = p->command;
  Commands().push_back(std::move(p));
  return cmd;
}

void Progress(const std::string& name, const std::string& message) {
  std::cerr << name << ": " << message << std::endl;
}

}  // namespace meshsense::lab

int main(int argc, char** argv) {
  using namespace meshsense::lab;
  CLI::App app{"meshsense offline experiments (no DDS): thesis results reproduced",
               "meshsense-lab"};
  app.require_subcommand(1);
  RegisterEstimationCommands(app);
  RegisterPlanningCommands(app);
  RegisterMissionLoopCommands(app);
  CLI11_PARSE(app, argc, argv);
  for (auto& c : Commands()) {
    if (!c->command->parsed()) continue;
    try {
      nlohmann::json out = c->run(c->flags);
      std::cout << (c->flags.json ? out.dump() : out.dump(2)) << std::endl;
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "meshsense-lab " << c->command->get_name() << ": error: " << e.what()
                << std::endl;
      return 1;
    }
  }
  return 1;
}
