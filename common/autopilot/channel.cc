#include "common/autopilot/channel.h"
#include "common/io/serial.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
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

namespace can = protocol::can;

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

class SocketCanChannel final : public FrameChannel {
 public:
  SocketCanChannel(std::string interface, std::vector<CanFilter> filters)
      : interface_(std::move(interface)), filters_(std::move(filters)) {}
  ~SocketCanChannel() override { Close(); }
  bool Open(std::string* error) override {
    Close();
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd_ < 0) {
      *error = Errno("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
      return false;
    }
    const unsigned index = if_nametoindex(interface_.c_str());
    if (index == 0) {
      *error = Errno("CAN interface " + interface_);
      Close();
      return false;
    }
    if (!filters_.empty()) {
      std::vector<can_filter> f;
      for (const auto& x : filters_) f.push_back({x.id, x.mask});
      if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(),
                     static_cast<socklen_t>(f.size() * sizeof(can_filter))) != 0) {
        *error = Errno("CAN_RAW_FILTER");
        Close();
        return false;
      }
    }
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      *error = Errno("bind to CAN interface " + interface_);
      Close();
      return false;
    }
    return true;
  }
  void Close() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool is_open() const override { return fd_ >= 0; }
  int fd() const override { return fd_; }
  int Read(can::CanFrame* out) override { return ReadCanFrame(fd_, out); }
  bool Write(const can::CanFrame& f) override { return WriteCanFrame(fd_, f); }
  std::string Describe() const override { return "socketcan " + interface_; }

 private:
  std::string interface_;
  std::vector<CanFilter> filters_;
  int fd_ = -1;
};

/// Frame I/O over a connected descriptor with software filters (seqpacket, socketpair).
class SoftFilteredChannel : public FrameChannel {
 public:
  explicit SoftFilteredChannel(std::vector<CanFilter> filters) : filters_(std::move(filters)) {}
  ~SoftFilteredChannel() override { Close(); }
  void Close() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool is_open() const override { return fd_ >= 0; }
  int fd() const override { return fd_; }
  int Read(can::CanFrame* out) override {
    while (true) {
      const int r = ReadCanFrame(fd_, out);
      if (r != 1) return r;
      if (FilterAccepts(filters_, *out)) return 1;
      ++filtered_;
    }
  }
  bool Write(const can::CanFrame& f) override { return WriteCanFrame(fd_, f); }

 protected:
  std::vector<CanFilter> filters_;
  int fd_ = -1;
};

class SeqpacketChannel final : public SoftFilteredChannel {
 public:
  SeqpacketChannel(std::string path, std::vector<CanFilter> filters)
      : SoftFilteredChannel(std::move(filters)), path_(std::move(path)) {}
  bool Open(std::string* error) override {
    Close();
    sockaddr_un addr{};
    if (path_.size() >= sizeof addr.sun_path) {
      *error = "socket path too long: " + path_;
      return false;
    }
    fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
      *error = Errno("socket(AF_UNIX, SOCK_SEQPACKET)");
      return false;
    }
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      *error = Errno("connect to " + path_);
      Close();
      return false;
    }
    SetNonBlocking(fd_);
    return true;
  }
  std::string Describe() const override { return "can over seqpacket " + path_; }

 private:
  std::string path_;
};

class FdFrameChannel final : public SoftFilteredChannel {
 public:
  FdFrameChannel(int fd, std::vector<CanFilter> filters) : SoftFilteredChannel(std::move(filters)) {
    fd_ = fd;
    SetNonBlocking(fd_);
  }
  bool Open(std::string* error) override {
    if (fd_ >= 0) return true;
    *error = "an adopted descriptor cannot be re-opened";
    return false;
  }
  std::string Describe() const override { return "can over fd " + std::to_string(fd_); }
};

}  // namespace

std::unique_ptr<ByteChannel> MakeSerialChannel(const std::string& device, int baud) {
  return std::make_unique<SerialChannel>(device, baud);
}
std::unique_ptr<ByteChannel> MakeUdpChannel(const std::string& local, const std::string& remote) {
  return std::make_unique<UdpChannel>(local, remote);
}
std::unique_ptr<FrameChannel> MakeSocketCanChannel(const std::string& interface,
                                                   std::vector<CanFilter> filters) {
  return std::make_unique<SocketCanChannel>(interface, std::move(filters));
}
std::unique_ptr<FrameChannel> MakeSeqpacketChannel(const std::string& path,
                                                   std::vector<CanFilter> filters) {
  return std::make_unique<SeqpacketChannel>(path, std::move(filters));
}
std::unique_ptr<FrameChannel> MakeFdFrameChannel(int fd, std::vector<CanFilter> filters) {
  return std::make_unique<FdFrameChannel>(fd, std::move(filters));
}

CanFilter VehicleFilter(uint8_t vehicle) {
  return {static_cast<uint32_t>(vehicle & can::kVehicleMask),
          can::kVehicleMask | CAN_EFF_FLAG | CAN_RTR_FLAG};
}

bool FilterAccepts(const std::vector<CanFilter>& filters, const can::CanFrame& f) {
  if (filters.empty()) return true;
  const uint32_t id = f.id | (f.extended ? CAN_EFF_FLAG : 0) | (f.rtr ? CAN_RTR_FLAG : 0);
  for (const auto& x : filters)
    if ((id & x.mask) == (x.id & x.mask)) return true;
  return false;
}

void ToLinux(const can::CanFrame& f, struct can_frame* out) {
  std::memset(out, 0, sizeof *out);
  out->can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.rtr) out->can_id |= CAN_RTR_FLAG;
  if (f.error) out->can_id |= CAN_ERR_FLAG;
  out->len = f.dlc > 8 ? 8 : f.dlc;
  std::memcpy(out->data, f.data.data(), 8);
}

can::CanFrame FromLinux(const struct can_frame& in) {
  can::CanFrame f;
  f.extended = (in.can_id & CAN_EFF_FLAG) != 0;
  f.rtr = (in.can_id & CAN_RTR_FLAG) != 0;
  f.error = (in.can_id & CAN_ERR_FLAG) != 0;
  f.id = in.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  f.dlc = in.len > 8 ? 8 : in.len;
  std::memcpy(f.data.data(), in.data, 8);
  return f;
}

int ReadCanFrame(int fd, can::CanFrame* out) {
  if (fd < 0) return -1;
  // One byte more than a frame, so an oversized packet shows as such instead of truncating.
  uint8_t buf[sizeof(struct can_frame) + 1];
  while (true) {
    const ssize_t r = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
    if (r < 0 && errno == ENOTSOCK) {
      const ssize_t rr = ::read(fd, buf, sizeof(struct can_frame));
      if (rr < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
      if (rr <= 0) return -1;
      if (rr != static_cast<ssize_t>(sizeof(struct can_frame))) return -2;
      struct can_frame f;
      std::memcpy(&f, buf, sizeof f);
      if (f.len > 8) return -2;
      *out = FromLinux(f);
      return 1;
    }
    if (r < 0) return -1;
    if (r == 0) {
      // End of stream, or a zero-length packet (malformed): only the first hangs up.
      pollfd p{fd, POLLIN | POLLRDHUP, 0};
      if (::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLRDHUP))) return -1;
      return -2;
    }
    if (r != static_cast<ssize_t>(sizeof(struct can_frame))) return -2;
    struct can_frame f;
    std::memcpy(&f, buf, sizeof f);
    if (f.len > 8) return -2;
    *out = FromLinux(f);
    return 1;
  }
}

bool WriteCanFrame(int fd, const can::CanFrame& f) {
  if (fd < 0) return false;
  struct can_frame lf;
  ToLinux(f, &lf);
  while (true) {
    const ssize_t w = ::send(fd, &lf, sizeof lf, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno == ENOTSOCK) return ::write(fd, &lf, sizeof lf) == sizeof lf;
    return w == static_cast<ssize_t>(sizeof lf);
  }
}

bool SocketCanAvailable(std::string* reason) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    *reason = Errno("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
    return false;
  }
  ::close(fd);
  return true;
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
