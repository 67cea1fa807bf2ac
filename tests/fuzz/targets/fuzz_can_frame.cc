// libFuzzer target: the CAN frame decoder (common/protocol/can_frames.h). The input is a sequence
// of 14-byte raw frames (id, flags, dlc, data, vehicle) as the socket layer hands them over, then
// the rest as candump-style text lines. A frame that decodes is encoded and decoded again and must
// then be stable; text that parses must print back to the same frame.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <variant>

#include "common/protocol/can_frames.h"

namespace can = meshsense::protocol::can;

namespace {

void Check(bool ok) {
  if (!ok) std::abort();
}

bool SameFrame(const can::CanFrame& a, const can::CanFrame& b) {
  return a.id == b.id && a.extended == b.extended && a.rtr == b.rtr && a.error == b.error &&
         a.dlc == b.dlc && std::memcmp(a.data.data(), b.data.data(), a.dlc > 8 ? 8 : a.dlc) == 0;
}

void DecodeOne(const can::CanFrame& f, uint8_t vehicle) {
  const can::Decoded d = can::Decode(f, vehicle);
  Check(can::ErrorName(d.error) != nullptr);
  if (d.error != can::DecodeError::kNone) return;
  Check(!f.extended && !f.rtr && !f.error && f.dlc <= 8);
  // Encode saturates symmetrically (an i16 of -32768 comes back as -32767), so the first
  // re-encoding may differ from the bus frame in that one step; from then on it is exact.
  const can::CanFrame back = can::Encode(d.message, vehicle);
  const can::Decoded again = can::Decode(back, vehicle);
  Check(again.error == can::DecodeError::kNone && again.message.index() == d.message.index());
  Check(SameFrame(back, can::Encode(again.message, vehicle)));
  if (const auto* c = std::get_if<can::CcLoiterCenter>(&d.message)) (void)can::CenterCheck(*c);
}

void TextOne(const std::string& line, uint8_t vehicle) {
  can::CanFrame f;
  if (!can::FromText(line, &f)) return;
  Check(f.dlc <= 8);
  can::CanFrame again;
  Check(can::FromText(can::ToText(f), &again) && SameFrame(f, again));
  DecodeOne(f, vehicle);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t raw_frames = data[0] % 16;
  ++data;
  --size;
  for (size_t k = 0; k < raw_frames && size >= 14; ++k, data += 14, size -= 14) {
    can::CanFrame f;
    std::memcpy(&f.id, data, 4);
    f.extended = data[4] & 1;
    f.rtr = data[4] & 2;
    f.error = data[4] & 4;
    if (!(data[4] & 8)) f.id &= can::kStandardIdMask;  // mostly standard ids, as on the bus
    f.dlc = data[5] & 0x0F;                            // struct can_frame carries up to 15
    std::memcpy(f.data.data(), data + 6, 8);
    const uint8_t vehicle = static_cast<uint8_t>(f.id & can::kVehicleMask);
    DecodeOne(f, vehicle);
    DecodeOne(f, static_cast<uint8_t>(vehicle + 1));
  }
  // The rest: candump text, one frame per line.
  const std::string text(reinterpret_cast<const char*>(data), size);
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    TextOne(text.substr(start, end - start), 1);
    start = end + 1;
  }
  return 0;
}
