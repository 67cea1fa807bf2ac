#pragma once
/// The receiving end of sd_notify: an AF_UNIX datagram socket a supervisor passes to a child as
/// NOTIFY_SOCKET, to learn when it is READY (systemd's Type=notify, for launchers and tests).

#include <string>
#include <vector>

namespace meshsense {

class NotifyListener {
 public:
  /// Binds a fresh socket at `path` (empty: in a new temporary directory, removed with the
  /// listener).
  explicit NotifyListener(const std::string& path = "");
  ~NotifyListener();
  NotifyListener(const NotifyListener&) = delete;
  NotifyListener& operator=(const NotifyListener&) = delete;

  const std::string& path() const { return path_; }
  /// Waits until a message containing `token` (e.g. "READY=1") arrives; false after timeout_s.
  bool WaitFor(const std::string& token, double timeout_s);
  /// Reads whatever arrived without waiting; true if any message contains `token`.
  bool Seen(const std::string& token);
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  void Drain(int timeout_ms);
  void Close();
  int fd_ = -1;
  bool bound_ = false;
  std::string path_;
  std::string own_dir_;  // the temporary directory made for the socket, if any
  std::vector<std::string> messages_;
};

}  // namespace meshsense
