#pragma once
/// Transports of the autopilot link, both ends: a serial device or UDP socket carrying MAVLink
/// bytes, and a CAN frame link (SocketCAN CAN_RAW, or a Unix SOCK_SEQPACKET socket carrying one
/// Linux `struct can_frame` per packet, for simulation and tests where the kernel has no AF_CAN).
/// All descriptors are non-blocking; nothing here throws in steady state.

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/protocol/can_frames.h"

struct can_frame;

namespace meshsense::autopilot {

/// A byte link, non-blocking.
class ByteChannel {
 public:
  virtual ~ByteChannel() = default;
  /// Opens (or re-opens) the link; false with a reason.
  virtual bool Open(std::string* error) = 0;
  virtual void Close() = 0;
  virtual bool is_open() const = 0;
  /// The descriptor to poll for readability (-1 when closed).
  virtual int fd() const = 0;
  /// Reads what is available: bytes read, 0 when nothing is waiting, -1 when the link broke
  /// (the caller closes and re-opens it).
  virtual ssize_t Read(uint8_t* buf, size_t n) = 0;
  /// Sends the bytes; false when the link refused them (full, closed, no peer yet).
  virtual bool Write(const uint8_t* data, size_t n) = 0;
  virtual std::string Describe() const = 0;
  /// A datagram link that learns its peer (UDP with no fixed remote): true when the datagram the
  /// last Read returned came from a sender other than the current peer (or before there is one).
  /// Its bytes must not steer the link: the caller checks them on their own and calls
  /// AdoptSender() only when they hold a valid frame from the configured autopilot. Streams and
  /// fixed remotes: always false.
  virtual bool last_read_from_stranger() const { return false; }
  /// Makes the sender of the last Read the peer that Write sends to (no-op unless
  /// last_read_from_stranger()).
  virtual void AdoptSender() {}
};

/// A serial device (or a pseudo-terminal, or a symlink to one) in raw 8N1 mode at `baud`.
/// Opening flushes stale input.
std::unique_ptr<ByteChannel> MakeSerialChannel(const std::string& device, int baud);
/// A UDP socket bound to `local` ("ip:port", port 0 = any), sending to `remote` ("ip:port"), or,
/// when `remote` is empty, to the peer the caller adopted (AdoptSender) from the datagrams it read:
/// a datagram from anyone else is only flagged (last_read_from_stranger), never followed.
std::unique_ptr<ByteChannel> MakeUdpChannel(const std::string& local, const std::string& remote);

/// A SocketCAN-style acceptance filter: a frame passes when (can_id & mask) == (id & mask), with
/// the Linux flag bits (CAN_EFF_FLAG, CAN_RTR_FLAG) inside id and mask.
struct CanFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
};
/// The filter of one vehicle's frames in the meshsense frame set: standard data frames whose low
/// five id bits are the vehicle.
CanFilter VehicleFilter(uint8_t vehicle);
/// Whether any filter accepts a frame (an empty list accepts everything), as CAN_RAW does.
bool FilterAccepts(const std::vector<CanFilter>& filters, const protocol::can::CanFrame& f);

/// Linux struct can_frame <-> our plain frame.
void ToLinux(const protocol::can::CanFrame& f, struct can_frame* out);
protocol::can::CanFrame FromLinux(const struct can_frame& f);

/// One frame from a CAN_RAW or SOCK_SEQPACKET descriptor: 1 read, 0 nothing waiting, -1 link
/// broken or closed, -2 a packet that is not one struct can_frame (skipped; the caller counts
/// it).
int ReadCanFrame(int fd, protocol::can::CanFrame* out);
/// One frame; false when it could not be sent whole.
bool WriteCanFrame(int fd, const protocol::can::CanFrame& f);

/// A CAN frame link, non-blocking.
class FrameChannel {
 public:
  virtual ~FrameChannel() = default;
  virtual bool Open(std::string* error) = 0;
  virtual void Close() = 0;
  virtual bool is_open() const = 0;
  virtual int fd() const = 0;
  /// 1 a frame that passed the filters, 0 nothing, -1 broken, -2 malformed packet (skipped).
  /// Frames the filters reject are dropped and counted in filtered().
  virtual int Read(protocol::can::CanFrame* out) = 0;
  virtual bool Write(const protocol::can::CanFrame& f) = 0;
  virtual std::string Describe() const = 0;
  uint64_t filtered() const { return filtered_; }

 protected:
  uint64_t filtered_ = 0;
};

/// SocketCAN: socket(PF_CAN, SOCK_RAW, CAN_RAW) bound to `interface`, filters in the kernel.
std::unique_ptr<FrameChannel> MakeSocketCanChannel(const std::string& interface,
                                                   std::vector<CanFilter> filters);
/// Connects to a Unix SOCK_SEQPACKET socket at `path` (the simulator's emulated bus); the same
/// frame I/O as SocketCAN, filters applied here.
std::unique_ptr<FrameChannel> MakeSeqpacketChannel(const std::string& path,
                                                   std::vector<CanFilter> filters);
/// Adopts a connected descriptor (one end of a socketpair); Open() cannot re-open it once closed.
std::unique_ptr<FrameChannel> MakeFdFrameChannel(int fd, std::vector<CanFilter> filters);
/// Whether this kernel lets us create a CAN_RAW socket (false with the reason).
bool SocketCanAvailable(std::string* reason);

// ---- the far end (simulator, tests) ---------------------------------------------------------

/// A pseudo-terminal pair: master (non-blocking, ours) and slave (kept open so the line never
/// hangs up when the other program closes and re-opens it), both raw.
struct Pty {
  int master = -1;
  int slave = -1;
  std::string slave_path;
  void Close();
};
bool OpenPty(Pty* out, std::string* error);
/// Makes `link` a symlink to `target`, replacing whatever is there.
bool ReplaceSymlink(const std::string& target, const std::string& link, std::string* error);
/// A listening Unix SOCK_SEQPACKET socket at `path` (replacing a stale socket file); -1 on error.
int ListenSeqpacket(const std::string& path, std::string* error);
/// A UDP socket bound to `address` ("ip:port", port 0 = any); the bound port in *port; -1 on
/// error.
int BindUdp(const std::string& address, int* port, std::string* error);
/// Sets O_NONBLOCK and FD_CLOEXEC.
void SetNonBlocking(int fd);

}  // namespace meshsense::autopilot
