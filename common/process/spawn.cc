#include "common/process/spawn.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace meshsense::process {

double MonotonicS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int ExitCode(int wait_status) {
  return WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : 128 + WTERMSIG(wait_status);
}

std::optional<int> WaitExit(pid_t pid, double timeout_s) {
  const double end = MonotonicS() + timeout_s;
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return ExitCode(status);
    if (r < 0 && errno == ECHILD) return -1;
    if (MonotonicS() >= end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a child's exit, bounded
  }
}

int Terminate(pid_t pid, double grace_s, bool group) {
  if (pid <= 0) return -1;
  const pid_t target = group ? -pid : pid;
  kill(target, SIGTERM);
  if (auto code = WaitExit(pid, grace_s)) return *code;
  kill(target, SIGKILL);
  return WaitExit(pid, 5.0).value_or(-1);
}

namespace {

int OpenOutput(const std::string& path, bool append, const std::string& program) {
  const int fd =
      open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd < 0)
    throw std::runtime_error("cannot start " + program + ": cannot open " + path + ": " +
                             std::strerror(errno));
  return fd;
}

}  // namespace

pid_t Spawn(const std::vector<std::string>& argv, const SpawnOptions& o) {
  if (argv.empty() || argv[0].empty()) throw std::runtime_error("cannot start: no program given");
  // Everything the child needs is made here: between fork and exec it only calls functions that
  // are safe in the child of a multithreaded process.
  std::vector<std::string> args = argv, envs;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    if (!o.env.count(kv.substr(0, kv.find('=')))) envs.push_back(kv);
  }
  for (const auto& [k, v] : o.env) envs.push_back(k + "=" + v);
  std::vector<char*> av, ev;
  for (auto& a : args) av.push_back(a.data());
  av.push_back(nullptr);
  for (auto& e : envs) ev.push_back(e.data());
  ev.push_back(nullptr);
  int out = -1, err = -1;
  if (!o.stdout_path.empty()) out = OpenOutput(o.stdout_path, o.append, argv[0]);
  if (!o.stderr_path.empty() && o.stderr_path != o.stdout_path) {
    try {
      err = OpenOutput(o.stderr_path, o.append, argv[0]);
    } catch (...) {
      if (out >= 0) close(out);
      throw;
    }
  } else if (!o.stderr_path.empty()) {
    err = out;
  }
  const int devnull = open("/dev/null", O_RDONLY | O_CLOEXEC);
  // An exec that fails reports its errno through this pipe; one that succeeds closes it.
  int report[2];
  if (pipe2(report, O_CLOEXEC) != 0) report[0] = report[1] = -1;
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    if (o.die_with_parent) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
    }
    if (o.own_process_group) setpgid(0, 0);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGPIPE, SIG_DFL);
    if (devnull >= 0) dup2(devnull, 0);
    if (out >= 0) dup2(out, 1);
    if (err >= 0) dup2(err, 2);
    if (o.search_path)
      execvpe(av[0], av.data(), ev.data());
    else
      execve(av[0], av.data(), ev.data());
    const int e = errno;
    if (report[1] >= 0) (void)!write(report[1], &e, sizeof e);
    _exit(127);
  }
  const int fork_errno = errno;
  for (int fd : {out, err == out ? -1 : err, devnull, report[1]})
    if (fd >= 0) close(fd);
  if (pid < 0) {
    if (report[0] >= 0) close(report[0]);
    throw std::runtime_error("cannot start " + argv[0] + ": fork: " + std::strerror(fork_errno));
  }
  if (o.own_process_group) setpgid(pid, pid);  // (also here: no race with the first signal)
  int exec_errno = 0;
  if (report[0] >= 0) {
    ssize_t n;
    do {
      n = read(report[0], &exec_errno, sizeof exec_errno);
    } while (n < 0 && errno == EINTR);
    close(report[0]);
    if (n != static_cast<ssize_t>(sizeof exec_errno)) exec_errno = 0;
  }
  if (exec_errno != 0) {
    waitpid(pid, nullptr, 0);
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(exec_errno));
  }
  return pid;
}

}  // namespace meshsense::process
