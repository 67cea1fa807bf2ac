#include "common/io/crc32c.h"

#include <array>

namespace meshsense::io {

namespace {

using Tables = std::array<std::array<uint32_t, 256>, 4>;

// Slicing-by-4 tables of a reflected polynomial, built at compile time.
constexpr Tables MakeTables(uint32_t polynomial) {
  Tables t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ polynomial : c >> 1;
    t[0][i] = c;
  }
  for (uint32_t i = 0; i < 256; ++i)
    for (int s = 1; s < 4; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xff];
  return t;
}

constexpr Tables kCastagnoli = MakeTables(0x82F63B78u);
constexpr Tables kIsoHdlc = MakeTables(0xEDB88320u);

uint32_t Update(const Tables& t, const void* data, size_t n, uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  while (n >= 4) {
    crc ^= static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
           static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
    crc = t[3][crc & 0xff] ^ t[2][(crc >> 8) & 0xff] ^ t[1][(crc >> 16) & 0xff] ^ t[0][crc >> 24];
    p += 4;
    n -= 4;
  }
  while (n--) crc = (crc >> 8) ^ t[0][(crc ^ *p++) & 0xff];
  return ~crc;
}

}  // namespace

uint32_t Crc32c(const void* data, size_t n, uint32_t crc) {
  return Update(kCastagnoli, data, n, crc);
}

uint32_t Crc32(const void* data, size_t n, uint32_t crc) { return Update(kIsoHdlc, data, n, crc); }

}  // namespace meshsense::io
