#pragma once
/// Serial ports in termios raw mode (8N1, no echo, no line editing or CR/LF translation, no flow
/// control) and pseudo-terminals that stand in for them in tests and simulated missions.

#include <sys/types.h>

#include <cstddef>
#include <string>

namespace meshsense::io {

/// True when termios has a speed constant for `baud` (e.g. 9600 ... 4000000).
bool IsSupportedBaud(int baud);

/// Puts an open terminal into raw mode at `baud`; false (errno set) on failure.
bool MakeRaw(int fd, int baud);

/// A receiver's serial device, read without blocking the caller for longer than a timeout.
class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort() { Close(); }
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens `device` (O_NOCTTY, non-blocking, exclusive) in raw mode at `baud`. False with a reason
  /// in *error when the device is missing or is not a terminal.
  bool Open(const std::string& device, int baud, std::string* error);
  /// Discards what the device buffered before now (returns how many bytes): after an open, a
  /// backlog would be stamped with the wrong arrival time and may start mid-line.
  size_t FlushInput();
  void Close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  /// Waits up to `timeout_ms` for bytes: > 0 bytes read, 0 none yet, -1 the device went away
  /// (hang-up, I/O error, removed); the port is closed then.
  ssize_t Read(char* buf, size_t n, int timeout_ms);

 private:
  int fd_ = -1;
};

/// A pseudo-terminal pair. The writer side (master) stands for the receiver; the slave's path is
/// what a SerialPort opens. The slave is put in raw mode and held open by this object (so bytes
/// written before the reader opens it are kept) until ReleaseSlave().
class PseudoTerminal {
 public:
  /// Throws std::runtime_error when no pseudo-terminal can be made.
  explicit PseudoTerminal(int baud = 115200);
  ~PseudoTerminal();
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;

  const std::string& slave_path() const { return slave_path_; }
  int master_fd() const { return master_; }
  /// Writes every byte (blocking while the reader is behind); false on error.
  bool Write(const void* data, size_t n);
  bool Write(const std::string& s) { return Write(s.data(), s.size()); }
  /// Closes our hold on the slave: from then on closing the master hangs the reader up.
  void ReleaseSlave();
  /// Closes both sides: the reader sees the device go away.
  void Close();

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

}  // namespace meshsense::io
