#pragma once
// Real-process helpers for integration tests: spawn a binary with captured output, wait for it
// with a bound, signal it; a systemd-style NOTIFY_SOCKET to learn when a service is READY (so
// tests synchronise on events, never on sleeps).

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/process/notify_listener.h"
#include "tests/support/temp_dir.h"

namespace meshsense::testing {

/// build/bin (from $MESHSENSE_BIN_DIR, set by CTest).
std::string BinDir();
/// The source tree (from $MESHSENSE_SOURCE_DIR).
std::string SourceDir();

class Process {
 public:
  /// Starts argv[0] (a path) with argv and extra environment; output goes to files in a temp dir.
  Process(std::vector<std::string> argv, std::map<std::string, std::string> env = {});
  ~Process();  // SIGKILLs if still running
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  bool Running();
  /// Waits up to timeout_s for exit; the exit status (WEXITSTATUS, or 128+signal) or nullopt.
  std::optional<int> Wait(double timeout_s);
  void Signal(int sig);
  std::string Stdout() const;
  std::string Stderr() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::string out_path_, err_path_;
};

/// An AF_UNIX datagram socket that collects sd_notify messages.
using NotifySocket = ::meshsense::NotifyListener;

/// Node.js (node or nodejs on $PATH) for the interop tests; empty when not installed.
std::string FindNode();

/// Steady time in seconds.
double NowS();

}  // namespace meshsense::testing
