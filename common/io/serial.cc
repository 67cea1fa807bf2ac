#include "common/io/serial.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace meshsense::io {

namespace {

bool BaudToSpeed(int baud, speed_t* out) {
  switch (baud) {
#define MESHSENSE_BAUD(b) \
  case b:                 \
    *out = B##b;          \
    return true;
    MESHSENSE_BAUD(1200)
    MESHSENSE_BAUD(2400)
    MESHSENSE_BAUD(4800)
    MESHSENSE_BAUD(9600)
    MESHSENSE_BAUD(19200)
    MESHSENSE_BAUD(38400)
    MESHSENSE_BAUD(57600)
    MESHSENSE_BAUD(115200)
    MESHSENSE_BAUD(230400)
    MESHSENSE_BAUD(460800)
    MESHSENSE_BAUD(500000)
    MESHSENSE_BAUD(576000)
    MESHSENSE_BAUD(921600)
    MESHSENSE_BAUD(1000000)
    MESHSENSE_BAUD(1500000)
    MESHSENSE_BAUD(2000000)
    MESHSENSE_BAUD(3000000)
    MESHSENSE_BAUD(4000000)
#undef MESHSENSE_BAUD
    default:
      return false;
  }
}

}  // namespace

bool IsSupportedBaud(int baud) {
  speed_t s;
  return BaudToSpeed(baud, &s);
}

bool MakeRaw(int fd, int baud) {
  speed_t speed;
  if (!BaudToSpeed(baud, &speed)) {
    errno = EINVAL;
    return false;
  }
  termios t{};
  if (tcgetattr(fd, &t) != 0) return false;
  cfmakeraw(&t);  // no echo, no canonical mode, no CR/LF translation, 8 bits
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  t.c_iflag &= ~(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (cfsetispeed(&t, speed) != 0 || cfsetospeed(&t, speed) != 0) return false;
  return tcsetattr(fd, TCSANOW, &t) == 0;
}

bool SerialPort::Open(const std::string& device, int baud, std::string* error) {
  Close();
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (error) *error = device + ": " + std::strerror(errno);
    return false;
  }
  if (!isatty(fd) || !MakeRaw(fd, baud)) {
    if (error) *error = device + ": not a usable terminal: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  ioctl(fd, TIOCEXCL);  // best effort: a second reader would steal bytes
  fd_ = fd;
  return true;
}

size_t SerialPort::FlushInput() {
  if (fd_ < 0) return 0;
  int pending = 0;
  if (ioctl(fd_, FIONREAD, &pending) != 0) pending = 0;
  tcflush(fd_, TCIFLUSH);
  return pending > 0 ? static_cast<size_t>(pending) : 0;
}

void SerialPort::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

ssize_t SerialPort::Read(char* buf, size_t n, int timeout_ms) {
  if (fd_ < 0) return -1;
  pollfd p{fd_, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r < 0) return errno == EINTR ? 0 : (Close(), -1);
  if (r == 0) return 0;
  if (p.revents & POLLIN) {
    const ssize_t got = ::read(fd_, buf, n);
    if (got > 0) return got;
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    Close();  // 0 (end of file) or an error such as EIO after a hang-up
    return -1;
  }
  if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
    Close();
    return -1;
  }
  return 0;
}

PseudoTerminal::PseudoTerminal(int baud) {
  master_ = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0)
    throw std::runtime_error(std::string("cannot create a pseudo-terminal: ") +
                             std::strerror(errno));
  char name[128];
  if (ptsname_r(master_, name, sizeof(name)) != 0)
    throw std::runtime_error("ptsname failed: " + std::string(std::strerror(errno)));
  slave_path_ = name;
  slave_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_ < 0 || !MakeRaw(slave_, baud))
    throw std::runtime_error("cannot open " + slave_path_ + ": " + std::strerror(errno));
}

PseudoTerminal::~PseudoTerminal() { Close(); }

bool PseudoTerminal::Write(const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(master_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN) {
        pollfd pf{master_, POLLOUT, 0};
        poll(&pf, 1, 100);
        continue;
      }
      return false;
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

void PseudoTerminal::ReleaseSlave() {
  if (slave_ >= 0) ::close(slave_);
  slave_ = -1;
}

void PseudoTerminal::Close() {
  ReleaseSlave();
  if (master_ >= 0) ::close(master_);
  master_ = -1;
}

}  // namespace meshsense::io
