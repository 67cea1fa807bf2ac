// CAN frame channels (docs/can.md): SocketCAN (AF_CAN raw sockets, where the kernel has
// them), a SOCK_SEQPACKET socket or any descriptor carrying Linux can_frame structs (the
// simulator's and the tests' stand-in for a CAN bus), and the frame codec shared by all three.
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/autopilot/channel.h"

namespace meshsense::autopilot {

namespace can = protocol::can;

namespace {

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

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

}  // namespace meshsense::autopilot
