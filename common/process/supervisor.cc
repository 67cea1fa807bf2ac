#include "common/process/supervisor.h"

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace meshsense::process {

Supervisor::Supervisor(std::string log_dir) : log_dir_(std::move(log_dir)) {}

Supervisor::~Supervisor() { StopAll(2.0); }

void Supervisor::Spawn(Proc& p) {
  // An empty log directory: the child writes to this process's own stdout and stderr (a
  // container's log, meshsense-node); otherwise both go to <log_dir>/<name>.log, appended.
  SpawnOptions o;
  o.env = p.spec.env;
  if (!log_dir_.empty()) o.stdout_path = o.stderr_path = log_dir_ + "/" + p.spec.name + ".log";
  o.append = true;
  o.own_process_group = true;  // signals reach a wrapper (unshare, podman) and its child
  o.die_with_parent = true;    // a killed supervisor leaks no process
  o.search_path = true;
  p.pid = process::Spawn(p.spec.argv, o);
  p.started_s = MonotonicS();
}

void Supervisor::Start(const ProcessSpec& spec) {
  Proc p;
  p.spec = spec;
  Spawn(p);
  procs_.push_back(std::move(p));
}

void Supervisor::Poll() {
  const double now = MonotonicS();
  for (auto& p : procs_) {
    if (p.pid > 0) {
      int status = 0;
      if (waitpid(p.pid, &status, WNOHANG) == p.pid) {
        const int code = ExitCode(status);
        if (on_exit) on_exit(p.spec.name, code);
        p.pid = -1;
        if (p.wanted && p.spec.restart) {
          if (now - p.started_s > 30.0) p.backoff_s = 0.5;
          p.restart_at_s = std::max(now + p.backoff_s, p.hold_until_s);
          spdlog::warn("{} exited ({}): restarting in {:.1f} s", p.spec.name, code,
                       p.restart_at_s - now);
          p.backoff_s = std::min(8.0, p.backoff_s * 2);
        } else {
          p.wanted = false;
        }
      }
    } else if (p.wanted && p.spec.restart && p.restart_at_s > 0 && now >= p.restart_at_s) {
      try {
        Spawn(p);
        ++p.restarts;
        ++restarts_;
        p.restart_at_s = 0;
      } catch (const std::exception& e) {
        spdlog::error("restarting {} failed: {}", p.spec.name, e.what());
        p.restart_at_s = now + p.backoff_s;
      }
    }
  }
}

namespace {
bool WaitGone(pid_t pid, double timeout_s) { return WaitExit(pid, timeout_s).has_value(); }
}  // namespace

void Supervisor::Stop(const std::string& name, double grace_s) {
  for (auto& p : procs_) {
    if (p.spec.name != name) continue;
    p.wanted = false;
    if (p.pid <= 0) continue;
    Terminate(p.pid, grace_s, /*group=*/true);
    p.pid = -1;
  }
}

int Supervisor::StopAll(double grace_s) {
  for (auto& p : procs_) p.wanted = false;
  for (auto it = procs_.rbegin(); it != procs_.rend(); ++it)
    if (it->pid > 0) kill(-it->pid, SIGTERM);
  const double end = MonotonicS() + grace_s;
  int killed = 0;
  for (auto& p : procs_) {
    if (p.pid <= 0) continue;
    if (!WaitGone(p.pid, std::max(0.0, end - MonotonicS()))) {
      spdlog::warn("{} did not stop within {:.1f} s: SIGKILL", p.spec.name, grace_s);
      kill(-p.pid, SIGKILL);
      WaitGone(p.pid, 5.0);
      ++killed;
    }
    p.pid = -1;
  }
  return killed;
}

void Supervisor::HoldRestart(const std::string& name, double seconds) {
  for (auto& p : procs_)
    if (p.spec.name == name) p.hold_until_s = MonotonicS() + seconds;
}

bool Supervisor::Kill(const std::string& name, int sig) {
  for (auto& p : procs_)
    if (p.spec.name == name && p.pid > 0) return kill(-p.pid, sig) == 0;
  return false;
}

bool Supervisor::Running(const std::string& name) const {
  for (const auto& p : procs_)
    if (p.spec.name == name) return p.pid > 0;
  return false;
}

pid_t Supervisor::Pid(const std::string& name) const {
  for (const auto& p : procs_)
    if (p.spec.name == name) return p.pid;
  return -1;
}

std::vector<std::string> Supervisor::Names() const {
  std::vector<std::string> n;
  for (const auto& p : procs_) n.push_back(p.spec.name);
  return n;
}

std::map<std::string, int> Supervisor::RestartsByName() const {
  std::map<std::string, int> m;
  for (const auto& p : procs_) m[p.spec.name] = p.restarts;
  return m;
}

}  // namespace meshsense::process
