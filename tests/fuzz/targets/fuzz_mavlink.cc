// libFuzzer target: the MAVLink 2/1 stream parser (common/protocol/mavlink.h). The input is a byte
// stream (serial) fed in chunks whose sizes come from the first byte; every delivered frame is
// decoded as its message type, re-encoded and parsed again.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "common/protocol/mavlink.h"

namespace mav = meshsense::protocol::mavlink;

namespace {

void Check(bool ok) {
  if (!ok) std::abort();
}

template <class T>
void RoundTrip(const mav::Frame& f) {
  const T m = f.As<T>();
  mav::Encoder enc(f.sysid, f.compid);
  const std::vector<uint8_t> bytes = enc.Encode(m);
  Check(bytes.size() <= mav::kMaxFrameLen);
  mav::Parser p;
  int frames = 0;
  p.Feed(bytes.data(), bytes.size(), [&](const mav::Frame& g) {
    ++frames;
    Check(g.msgid == T::kId && g.sysid == f.sysid && g.compid == f.compid && !g.v1);
  });
  Check(frames == 1 && p.stats().crc_errors == 0);
}

void Decode(const mav::Frame& f) {
  Check(f.len <= mav::kMaxPayloadLen);
  const mav::MessageInfo* info = mav::FindMessage(f.msgid);
  Check(info != nullptr && f.len <= info->len);
  switch (f.msgid) {
    case mav::Heartbeat::kId:
      return RoundTrip<mav::Heartbeat>(f);
    case mav::Attitude::kId:
      return RoundTrip<mav::Attitude>(f);
    case mav::LocalPositionNed::kId:
      return RoundTrip<mav::LocalPositionNed>(f);
    case mav::GlobalPositionInt::kId:
      return RoundTrip<mav::GlobalPositionInt>(f);
    case mav::VfrHud::kId:
      return RoundTrip<mav::VfrHud>(f);
    case mav::CommandLong::kId:
      return RoundTrip<mav::CommandLong>(f);
    case mav::CommandAck::kId:
      return RoundTrip<mav::CommandAck>(f);
    case mav::SetAttitudeTarget::kId: {
      const auto m = f.As<mav::SetAttitudeTarget>();
      double roll, pitch, yaw;
      mav::EulerFromQuaternion(m.q, &roll, &pitch, &yaw);
      return RoundTrip<mav::SetAttitudeTarget>(f);
    }
    default:
      std::abort();  // the parser delivers known messages only
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t chunk = 1 + data[0] % 97;
  ++data;
  --size;
  mav::Parser parser;
  uint64_t frames = 0;
  for (size_t off = 0; off < size; off += chunk) {
    const size_t n = size - off < chunk ? size - off : chunk;
    parser.Feed(data + off, n, [&](const mav::Frame& f) {
      ++frames;
      Decode(f);
    });
    Check(parser.pending() <= off + n);
  }
  const mav::ParserStats& st = parser.stats();
  Check(st.frames == frames && st.v1_frames <= st.frames && st.bytes_skipped <= size);
  // The same bytes in one piece deliver the same frames (framing does not depend on chunking).
  mav::Parser whole;
  uint64_t frames_whole = 0;
  whole.Feed(data, size, [&](const mav::Frame&) { ++frames_whole; });
  Check(frames_whole == frames);
  parser.Reset();
  Check(parser.pending() == 0);
  return 0;
}
