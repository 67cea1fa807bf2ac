#pragma once
/// Running system commands (ip, nft) without a shell: argv, optional stdin text, captured output.

#include <string>
#include <vector>

namespace meshsense::netns {

struct CommandResult {
  int exit_code = -1;  ///< 127 when the program could not start, 128+signal when killed
  std::string output;  ///< stdout and stderr together
};

/// Runs argv[0] (searched in PATH) and waits for it.
CommandResult RunCommand(const std::vector<std::string>& argv, const std::string& stdin_text = "");
/// Runs and throws std::runtime_error with the command and its output unless it exits 0.
std::string RunChecked(const std::vector<std::string>& argv, const std::string& stdin_text = "");

}  // namespace meshsense::netns
