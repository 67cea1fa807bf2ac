#include "tests/support/process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/process/spawn.h"

namespace meshsense::testing {

std::string FindNode() {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/usr/local/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    for (const char* name : {"node", "nodejs"}) {
      const std::string p = dir + "/" + name;
      if (access(p.c_str(), X_OK) == 0) return p;
    }
  }
  return "";
}

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string BinDir() {
  const char* d = std::getenv("MESHSENSE_BIN_DIR");
  return d ? d : "build/bin";
}

std::string SourceDir() {
  const char* d = std::getenv("MESHSENSE_SOURCE_DIR");
  if (d && *d) return d;
#ifdef MESHSENSE_SOURCE_DIR
  return MESHSENSE_SOURCE_DIR;
#else
  return ".";
#endif
}

Process::Process(std::vector<std::string> argv, std::map<std::string, std::string> env) {
  std::string dir = MakeTempDir("proc");
  out_path_ = dir + "/stdout";
  err_path_ = dir + "/stderr";
  process::SpawnOptions o;
  o.env = std::move(env);
  o.stdout_path = out_path_;
  o.stderr_path = err_path_;
  pid_ = process::Spawn(argv, o);
}

Process::~Process() {
  if (Running()) {
    kill(pid_, SIGKILL);
    Wait(10);
  }
}

bool Process::Running() {
  if (status_) return false;
  int st = 0;
  pid_t r = waitpid(pid_, &st, WNOHANG);
  if (r == pid_) {
    status_ = process::ExitCode(st);
    return false;
  }
  return true;
}

std::optional<int> Process::Wait(double timeout_s) {
  const double deadline = NowS() + timeout_s;
  while (Running()) {
    if (NowS() > deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a child's exit, bounded
  }
  return status_;
}

void Process::Signal(int sig) {
  if (Running()) kill(pid_, sig);
}

static std::string ReadFile(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Process::Stdout() const { return ReadFile(out_path_); }
std::string Process::Stderr() const { return ReadFile(err_path_); }

}  // namespace meshsense::testing
