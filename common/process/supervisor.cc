#include "common/process/supervisor.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>

extern char** environ;

namespace meshsense::process {

double MonotonicS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Supervisor::Supervisor(std::string log_dir) : log_dir_(std::move(log_dir)) {}

Supervisor::~Supervisor() { StopAll(2.0); }

void Supervisor::Spawn(Proc& p) {
  // An empty log directory: the child writes to this process's own stdout and stderr (a
  // container's log, meshsense-node); otherwise to <log_dir>/<name>.log.
  const std::string log = log_dir_.empty() ? "" : log_dir_ + "/" + p.spec.name + ".log";
  std::vector<std::string> envs;
  for (char** e = environ; *e; ++e) {
    std::string kv = *e;
    if (!p.spec.env.count(kv.substr(0, kv.find('=')))) envs.push_back(kv);
  }
  for (const auto& [k, v] : p.spec.env) envs.push_back(k + "=" + v);
  std::vector<char*> av, ev;
  for (auto& a : p.spec.argv) av.push_back(a.data());
  av.push_back(nullptr);
  for (auto& e : envs) ev.push_back(e.data());
  ev.push_back(nullptr);
  const int fd =
      log.empty() ? -1 : open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (!log.empty() && fd < 0)
    throw std::runtime_error("cannot open log " + log + ": " + std::strerror(errno));
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    if (fd >= 0) close(fd);
    throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    setpgid(0, 0);  // its own process group: signals reach a wrapper (unshare) and its child
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGPIPE, SIG_DFL);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    execvpe(av[0], av.data(), ev.data());
    dprintf(2, "cannot execute %s: %s\n", av[0], std::strerror(errno));
    _exit(127);
  }
  if (fd >= 0) close(fd);
  setpgid(pid, pid);  // (also here: no race with the first signal)
  p.pid = pid;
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
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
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
bool WaitGone(pid_t pid, double timeout_s) {
  const double end = MonotonicS() + timeout_s;
  while (MonotonicS() < end) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid || (r < 0 && errno == ECHILD)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // bounded wait for a child's exit
  }
  return false;
}
}  // namespace

void Supervisor::Stop(const std::string& name, double grace_s) {
  for (auto& p : procs_) {
    if (p.spec.name != name) continue;
    p.wanted = false;
    if (p.pid <= 0) continue;
    kill(-p.pid, SIGTERM);
    if (!WaitGone(p.pid, grace_s)) {
      kill(-p.pid, SIGKILL);
      WaitGone(p.pid, 5.0);
    }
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
