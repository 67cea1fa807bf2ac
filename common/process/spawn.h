#pragma once
// Starting one child process: the one way meshsense starts a program it then watches (the
// supervisor of missions and nodes, the integration tests' processes, meshsense-ping's pipeline
// children). Commands run to completion with captured output are common/netns/command.h's.

#include <sys/types.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace meshsense::process {

struct SpawnOptions {
  /// Added to this process's environment, replacing a variable of the same name.
  std::map<std::string, std::string> env;
  /// Files for the child's stdout and stderr; empty: this process's own. The same path for both:
  /// one file.
  std::string stdout_path, stderr_path;
  bool append = false;  ///< append to the files (a restarted process's log), not truncate
  bool own_process_group = false;  ///< its own process group: a signal to -pid reaches its children
  bool die_with_parent = false;    ///< SIGKILLed when the thread that started it exits
  bool search_path = false;        ///< argv[0] may be a name found in PATH
};

/// Starts argv with stdin from /dev/null, an empty signal mask and SIGPIPE at its default. Throws
/// std::runtime_error, naming the program and the reason, when a file cannot be opened or the
/// program cannot be executed (the child is reaped then).
pid_t Spawn(const std::vector<std::string>& argv, const SpawnOptions& options = {});

/// A waitpid status as an exit code: the exit status, or 128 + the signal that ended it.
int ExitCode(int wait_status);

/// Waits up to timeout_s for the child `pid` to exit (polling every 5 ms, bounded); its exit
/// code, or nullopt while it still runs. A pid that is not (or no longer) our child: -1.
std::optional<int> WaitExit(pid_t pid, double timeout_s);

/// Stops the child `pid` (with `group`, its process group): SIGTERM, then SIGKILL if it has not
/// exited after grace_s (then waited for up to 5 s more). Its exit code; -1 if it was not our child
/// or would not die.
int Terminate(pid_t pid, double grace_s, bool group = false);

/// Seconds on the monotonic clock.
double MonotonicS();

}  // namespace meshsense::process
