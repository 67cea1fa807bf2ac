#pragma once
// meshsense-lab: offline experiments, no DDS. Each area registers its subcommands; every subcommand
// takes --runs N --seed S --json, prints one JSON object on stdout and progress on stderr.
// Same seed, same numbers.

#include <cstdint>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace meshsense::lab {

struct CommonFlags {
  int runs = 50;
  uint64_t seed = 1;
  bool json = false;
};

/// Adds a subcommand with the common flags (default run count `default_runs`); `run` is called
/// with them after parsing and returns the JSON result.
CLI::App* AddCommand(CLI::App& app, const std::string& name, const std::string& description,
                     int default_runs, std::function<nlohmann::json(const CommonFlags&)> run);

/// Progress line on stderr ("name: message").
void Progress(const std::string& name, const std::string& message);

// One registration function per area (lab_estimation.cc, lab_planning.cc).
void RegisterEstimationCommands(CLI::App& app);
void RegisterPlanningCommands(CLI::App& app);
void RegisterMissionLoopCommands(CLI::App& app);  // lab_mission.cc

}  // namespace meshsense::lab
