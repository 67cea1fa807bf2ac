#pragma once
/// Reflected table-driven CRC-32s: CRC-32C (Castagnoli, polynomial 0x82F63B78), as used by iSCSI,
/// ext4, LevelDB and our journal, and CRC-32 (ISO-HDLC, polynomial 0xEDB88320), as used by zlib,
/// PNG and MCAP.

#include <cstddef>
#include <cstdint>

namespace meshsense::io {

/// CRC-32C of `n` bytes, continuing from `crc` (0 to start). Crc32c("123456789") == 0xE3069283.
uint32_t Crc32c(const void* data, size_t n, uint32_t crc = 0);

/// CRC-32 of `n` bytes, continuing from `crc` (0 to start). Crc32("123456789") == 0xCBF43926.
uint32_t Crc32(const void* data, size_t n, uint32_t crc = 0);

}  // namespace meshsense::io
