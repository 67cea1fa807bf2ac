#pragma once
/// Little-endian field access for wire formats (independent of the host's byte order).

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace meshsense::protocol {

inline void PutU8(uint8_t* p, uint8_t v) { p[0] = v; }
inline void PutU16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void PutU32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void PutI16(uint8_t* p, int16_t v) { PutU16(p, static_cast<uint16_t>(v)); }
inline void PutI32(uint8_t* p, int32_t v) { PutU32(p, static_cast<uint32_t>(v)); }
inline void PutF32(uint8_t* p, float v) { PutU32(p, std::bit_cast<uint32_t>(v)); }

inline uint8_t GetU8(const uint8_t* p) { return p[0]; }
inline uint16_t GetU16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
inline uint32_t GetU32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}
inline int16_t GetI16(const uint8_t* p) { return static_cast<int16_t>(GetU16(p)); }
inline int32_t GetI32(const uint8_t* p) { return static_cast<int32_t>(GetU32(p)); }
inline float GetF32(const uint8_t* p) { return std::bit_cast<float>(GetU32(p)); }

/// The same, chosen by the field's type (a message layout's generic Pack and Unpack).
inline void Put(uint8_t* p, uint8_t v) { PutU8(p, v); }
inline void Put(uint8_t* p, uint16_t v) { PutU16(p, v); }
inline void Put(uint8_t* p, int16_t v) { PutI16(p, v); }
inline void Put(uint8_t* p, uint32_t v) { PutU32(p, v); }
inline void Put(uint8_t* p, int32_t v) { PutI32(p, v); }
inline void Put(uint8_t* p, float v) { PutF32(p, v); }
template <std::size_t N>
void Put(uint8_t* p, const std::array<float, N>& v) {
  for (std::size_t i = 0; i < N; ++i) PutF32(p + 4 * i, v[i]);
}
inline void Get(const uint8_t* p, uint8_t& v) { v = GetU8(p); }
inline void Get(const uint8_t* p, uint16_t& v) { v = GetU16(p); }
inline void Get(const uint8_t* p, int16_t& v) { v = GetI16(p); }
inline void Get(const uint8_t* p, uint32_t& v) { v = GetU32(p); }
inline void Get(const uint8_t* p, int32_t& v) { v = GetI32(p); }
inline void Get(const uint8_t* p, float& v) { v = GetF32(p); }
template <std::size_t N>
void Get(const uint8_t* p, std::array<float, N>& v) {
  for (std::size_t i = 0; i < N; ++i) v[i] = GetF32(p + 4 * i);
}

}  // namespace meshsense::protocol
