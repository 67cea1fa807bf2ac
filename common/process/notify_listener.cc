#include "common/process/notify_listener.h"

#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace meshsense {

namespace {
double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

NotifyListener::NotifyListener(const std::string& path) : path_(path) {
  if (path_.empty()) {
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "meshsense-notify-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    own_dir_ = tmpl;
    path_ = tmpl + "/notify.sock";
  }
  fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path)) {
    const std::string error = "notify socket path too long: " + path_;
    Close();
    throw std::runtime_error(error);
  }
  std::strncpy(addr.sun_path, path_.c_str(), sizeof(addr.sun_path) - 1);
  unlink(path_.c_str());
  if (fd_ < 0 || bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    const std::string error = "cannot bind the notify socket " + path_;
    Close();
    throw std::runtime_error(error);
  }
  bound_ = true;
}

NotifyListener::~NotifyListener() { Close(); }

void NotifyListener::Close() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  if (bound_ || !own_dir_.empty()) unlink(path_.c_str());
  if (!own_dir_.empty()) rmdir(own_dir_.c_str());
}

void NotifyListener::Drain(int timeout_ms) {
  char buf[4096];
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return;
  while (true) {
    ssize_t n = recv(fd_, buf, sizeof(buf), MSG_DONTWAIT);
    if (n <= 0) return;
    messages_.emplace_back(buf, static_cast<size_t>(n));
  }
}

bool NotifyListener::Seen(const std::string& token) {
  Drain(0);
  for (const auto& m : messages_)
    if (m.find(token) != std::string::npos) return true;
  return false;
}

bool NotifyListener::WaitFor(const std::string& token, double timeout_s) {
  const double deadline = Now() + timeout_s;
  while (true) {
    for (const auto& m : messages_)
      if (m.find(token) != std::string::npos) return true;
    const double left = deadline - Now();
    if (left <= 0) return false;
    Drain(static_cast<int>(left * 1000) + 1);
  }
}

}  // namespace meshsense
