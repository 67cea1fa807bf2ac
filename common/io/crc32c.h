#pragma once
/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), as used by iSCSI, ext4 and LevelDB.

#include <cstddef>
#include <cstdint>

namespace meshsense::io {

/// CRC-32C of `n` bytes, continuing from `crc` (0 to start). Crc32c("123456789") == 0xE3069283.
uint32_t Crc32c(const void* data, size_t n, uint32_t crc = 0);

}  // namespace meshsense::io
