#pragma once
// Starts processes and keeps them running as systemd would (Restart=on-failure with backoff), with
// their output in log files or inherited: every process of a mission (meshsense-mission) and the
// services of one node in a container (meshsense-node). Children die with the supervisor
// (PR_SET_PDEATHSIG), so a killed supervisor leaks no process.

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/process/spawn.h"

namespace meshsense::process {

struct ProcessSpec {
  std::string name;               ///< "<node>-<service>", also the log file's name
  std::vector<std::string> argv;  ///< argv[0] is a path (or found in PATH)
  std::map<std::string, std::string> env;
  bool restart = true;  ///< restart when it exits unexpectedly
};

class Supervisor {
 public:
  /// Each child's output goes to `<log_dir>/<name>.log`, or, with an empty `log_dir`, to this
  /// process's own stdout and stderr.
  explicit Supervisor(std::string log_dir);
  ~Supervisor();  ///< stops everything still running

  /// Starts a process now (throws std::runtime_error if it cannot be started: a log that cannot
  /// be opened, a program that cannot be executed). A restart that fails is retried with backoff.
  void Start(const ProcessSpec& spec);
  /// Reaps exited children and restarts those that should run (backoff 0.5 s doubling to 8 s,
  /// reset after 30 s of running). Call often.
  void Poll();
  /// SIGTERM to every process (in reverse start order), SIGKILL after `grace_s`; waits for all.
  /// Returns how many had to be killed.
  int StopAll(double grace_s = 5.0);
  /// Stops one process by name (SIGTERM, then SIGKILL after grace); it is not restarted.
  void Stop(const std::string& name, double grace_s = 5.0);
  /// Sends a signal to a running process (fault injection); an unexpected exit is then restarted.
  bool Kill(const std::string& name, int sig);
  /// The next restart of `name` waits at least until `seconds` from now (an outage, as a crash
  /// loop held off by systemd's restart rate limit would be).
  void HoldRestart(const std::string& name, double seconds);

  bool Running(const std::string& name) const;
  pid_t Pid(const std::string& name) const;
  int restarts() const { return restarts_; }
  int started() const { return static_cast<int>(procs_.size()); }
  std::vector<std::string> Names() const;
  /// Restarts per process name.
  std::map<std::string, int> RestartsByName() const;
  /// Called with (name, exit status) whenever a process exits.
  std::function<void(const std::string&, int)> on_exit;

 private:
  struct Proc {
    ProcessSpec spec;
    pid_t pid = -1;
    bool wanted = true;
    int restarts = 0;
    double started_s = 0;
    double restart_at_s = 0;
    double backoff_s = 0.5;
    double hold_until_s = 0;
  };
  void Spawn(Proc& p);
  std::string log_dir_;
  std::vector<Proc> procs_;
  int restarts_ = 0;
};

}  // namespace meshsense::process
