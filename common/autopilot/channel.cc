// Byte channels to an autopilot (docs/mavlink.md): a serial port and a UDP socket; and the test
// rigs' helpers (pseudo-terminals, symlinks, listening sockets). CAN frame channels:
// can_channel.cc.
#include "common/autopilot/channel.h"
#include "common/io/serial.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace meshsense::autopilot {

namespace {

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

bool ParseAddress(const std::string& text, sockaddr_in* out, std::string* error) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) {
    *error = "'" + text + "' is not ip:port";
    return false;
  }
  std::memset(out, 0, sizeof *out);
  out->sin_family = AF_INET;
  const std::string host = text.substr(0, colon);
  int port = -1;
  try {
    port = std::stoi(text.substr(colon + 1));
  } catch (...) {
  }
  if (port < 0 || port > 65535 || inet_pton(AF_INET, host.c_str(), &out->sin_addr) != 1) {
    *error = "'" + text + "' is not ip:port";
    return false;
  }
  out->sin_port = htons(static_cast<uint16_t>(port));
  return true;
}

class SerialChannel final : public ByteChannel {
 public:
  SerialChannel(std::string device, int baud) : device_(std::move(device)), baud_(baud) {}
  ~SerialChannel() override { Close(); }
  // One serial port for the receiver and the autopilot (common/io/serial.h): raw mode at a
  // supported rate (anything else fails the open: the gateway's config refuses it first),
  // exclusive, and the bytes buffered before the open discarded.
  bool Open(std::string* error) override {
    Close();
    if (!port_.Open(device_, baud_, error)) return false;
    port_.FlushInput();
    return true;
  }
  void Close() override { port_.Close(); }
  bool is_open() const override { return port_.is_open(); }
  int fd() const override { return port_.fd(); }
  ssize_t Read(uint8_t* buf, size_t n) override {
    if (!port_.is_open()) return -1;
    const ssize_t r = ::read(port_.fd(), buf, n);
    if (r > 0) return r;
    if (r < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    return -1;  // 0: hang-up (EOF); EIO: the other side of a pty went away
  }
  bool Write(const uint8_t* data, size_t n) override {
    if (!port_.is_open()) return false;
    size_t done = 0;
    while (done < n) {
      const ssize_t w = ::write(port_.fd(), data + done, n - done);
      if (w > 0) {
        done += static_cast<size_t>(w);
        continue;
      }
      if (w < 0 && errno == EINTR) continue;
      return false;  // EAGAIN: the line is full; the frame is dropped (counted by the caller)
    }
    return true;
  }
  std::string Describe() const override { return "serial " + device_; }

 private:
  std::string device_;
  int baud_;
  io::SerialPort port_;
};

class UdpChannel final : public ByteChannel {
 public:
  UdpChannel(std::string local, std::string remote)
      : local_(std::move(local)), remote_text_(std::move(remote)) {}
  ~UdpChannel() override { Close(); }
  bool Open(std::string* error) override {
    Close();
    have_remote_ = stranger_ = false;
    if (!remote_text_.empty()) {
      if (!ParseAddress(remote_text_, &remote_, error)) return false;
      have_remote_ = true;
    }
    int port = 0;
    fd_ = BindUdp(local_, &port, error);
    return fd_ >= 0;
  }
  void Close() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool is_open() const override { return fd_ >= 0; }
  int fd() const override { return fd_; }
  ssize_t Read(uint8_t* buf, size_t n) override {
    if (fd_ < 0) return -1;
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t r = ::recvfrom(fd_, buf, n, 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (r >= 0) {
      if (remote_text_.empty()) {
        last_from_ = from;
        stranger_ = !have_remote_ || from.sin_addr.s_addr != remote_.sin_addr.s_addr ||
                    from.sin_port != remote_.sin_port;
      }
      return r;
    }
    if (errno == EAGAIN || errno == EINTR || errno == ECONNREFUSED) return 0;
    return -1;
  }
  bool Write(const uint8_t* data, size_t n) override {
    if (fd_ < 0 || !have_remote_) return false;
    const ssize_t w =
        ::sendto(fd_, data, n, 0, reinterpret_cast<const sockaddr*>(&remote_), sizeof remote_);
    return w == static_cast<ssize_t>(n);
  }
  std::string Describe() const override {
    return "udp " + local_ + " -> " +
           (remote_text_.empty() ? "<the autopilot's address>" : remote_text_);
  }
  bool last_read_from_stranger() const override { return stranger_; }
  void AdoptSender() override {
    if (!stranger_) return;
    remote_ = last_from_;
    have_remote_ = true;
    stranger_ = false;
  }

 private:
  std::string local_, remote_text_;
  sockaddr_in remote_{}, last_from_{};
  bool have_remote_ = false, stranger_ = false;
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<ByteChannel> MakeSerialChannel(const std::string& device, int baud) {
  return std::make_unique<SerialChannel>(device, baud);
}
std::unique_ptr<ByteChannel> MakeUdpChannel(const std::string& local, const std::string& remote) {
  return std::make_unique<UdpChannel>(local, remote);
}
void Pty::Close() {
  if (master >= 0) ::close(master);
  if (slave >= 0) ::close(slave);
  master = slave = -1;
}

bool OpenPty(Pty* out, std::string* error) {
  int m = -1, s = -1;
  char name[256] = {0};
  if (openpty(&m, &s, name, nullptr, nullptr) != 0) {
    *error = Errno("openpty");
    return false;
  }
  // Raw both ways (a pseudo-terminal has no real rate: any supported one).
  if (!io::MakeRaw(s, 115200)) {
    *error = Errno("cannot make the pseudo-terminal raw");
    ::close(m);
    ::close(s);
    return false;
  }
  io::MakeRaw(m, 115200);  // the master's settings are the pair's; the slave's call decided
  SetNonBlocking(m);
  fcntl(s, F_SETFD, FD_CLOEXEC);
  out->master = m;
  out->slave = s;
  out->slave_path = name;
  return true;
}

bool ReplaceSymlink(const std::string& target, const std::string& link, std::string* error) {
  const std::string tmp = link + ".tmp" + std::to_string(::getpid());
  ::unlink(tmp.c_str());
  if (::symlink(target.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), link.c_str()) != 0) {
    *error = Errno("symlink " + link + " -> " + target);
    ::unlink(tmp.c_str());
    return false;
  }
  return true;
}

int ListenSeqpacket(const std::string& path, std::string* error) {
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path) {
    *error = "socket path too long: " + path;
    return -1;
  }
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    *error = Errno("socket(AF_UNIX, SOCK_SEQPACKET)");
    return -1;
  }
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) ::unlink(path.c_str());
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 4) != 0) {
    *error = Errno("listen on " + path);
    ::close(fd);
    return -1;
  }
  return fd;
}

int BindUdp(const std::string& address, int* port, std::string* error) {
  sockaddr_in addr{};
  if (!ParseAddress(address, &addr, error)) return -1;
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    *error = Errno("socket(AF_INET, SOCK_DGRAM)");
    return -1;
  }
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    *error = Errno("bind udp " + address);
    ::close(fd);
    return -1;
  }
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  *port = ntohs(addr.sin_port);
  return fd;
}

void SetNonBlocking(int fd) {
  if (fd < 0) return;
  const int flags = fcntl(fd, F_GETFL, 0);
  fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  fcntl(fd, F_SETFD, FD_CLOEXEC);
}

}  // namespace meshsense::autopilot
