#pragma once
// meshsense-lab: offline experiments, no DDS. Each area registers its subcommands; every subcommand
// takes --runs N --seed S --json, prints one JSON object on stdout and progress on stderr.
// Same seed, same numbers.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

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

/// Runs f(i) for i = 0..jobs-1 on `threads` threads; results land by index, so the output does not
/// depend on the thread count. Reports progress ("name: d/jobs unit") every `every` jobs and at
/// the end.
template <typename R, typename F>
std::vector<R> ParallelJobs(int jobs, int threads, const std::string& name, const char* unit,
                            int every, F f) {
  std::vector<R> out(jobs);
  std::atomic<int> next{0}, done{0};
  std::mutex mu;
  auto worker = [&] {
    for (int i; (i = next++) < jobs;) {
      out[i] = f(i);
      const int d = ++done;
      if (d % std::max(1, every) == 0 || d == jobs) {
        std::lock_guard<std::mutex> lock(mu);
        Progress(name, std::to_string(d) + "/" + std::to_string(jobs) + " " + unit);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < std::max(1, threads); ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return out;
}

// One registration function per area (lab_estimation.cc, lab_planning.cc).
void RegisterEstimationCommands(CLI::App& app);
void RegisterPlanningCommands(CLI::App& app);
void RegisterMissionLoopCommands(CLI::App& app);  // lab_mission.cc

}  // namespace meshsense::lab
