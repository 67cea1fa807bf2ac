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
/// Moves the calling thread into the network namespace at `path` (/run/netns/NAME); threads it
/// starts afterwards and sockets it makes live there. Throws std::runtime_error naming `what`.
void EnterNetworkNamespace(const std::string& path, const std::string& what);

}  // namespace meshsense::netns
