#pragma once
/// The journal record of one RSSI measurement, shared by the ingest journal (on the aircraft) and
/// the fusion journal (on the ground): 64 bytes, little-endian, field by field (docs/datapath.md).

#include <cstdint>
#include <cstring>

namespace meshsense::io {

/// Journal kinds (file header tag).
inline constexpr uint32_t kIngestJournal = 0x494E4731;  // "ING1"
inline constexpr uint32_t kFusionJournal = 0x46555331;  // "FUS1"

/// What fusion did with a measurement (ingest writes kFusedLive, the zero value). Both kFused*
/// are fused: kFusedLive by the live filter as it arrived and by the batch, kFusedLate by the
/// batch only.
enum class SampleStatus : uint8_t {
  kFusedLive = 0,  ///< fused live by the sequential filter (and used by the batch)
  kFusedLate = 1,  ///< arrived by backfill or out of order: fused by the batch only
  kNoPose = 2,     ///< held, not fused: no valid pose
  kRejected = 3,   ///< held, not fused: failed a sanity check
  kLost = 4,       ///< the source said it cannot supply this seq (tombstone)
};

struct SampleRecord {
  uint64_t seq = 0;
  int64_t stamp_ns = 0;
  uint32_t vehicle_id = 0;
  uint32_t emitter_id = 0;
  float rssi_dbm = 0;
  float psi_rad = 0;
  double x_m = 0, y_m = 0, z_m = 0;
  uint8_t flags = 0;  ///< RssiSample.flags
  SampleStatus status = SampleStatus::kFusedLive;
};

inline constexpr size_t kSampleRecordBytes = 64;

inline void EncodeSample(const SampleRecord& r, char out[kSampleRecordBytes]) {
  std::memset(out, 0, kSampleRecordBytes);
  std::memcpy(out + 0, &r.seq, 8);
  std::memcpy(out + 8, &r.stamp_ns, 8);
  std::memcpy(out + 16, &r.vehicle_id, 4);
  std::memcpy(out + 20, &r.emitter_id, 4);
  std::memcpy(out + 24, &r.rssi_dbm, 4);
  std::memcpy(out + 28, &r.psi_rad, 4);
  std::memcpy(out + 32, &r.x_m, 8);
  std::memcpy(out + 40, &r.y_m, 8);
  std::memcpy(out + 48, &r.z_m, 8);
  out[56] = static_cast<char>(r.flags);
  out[57] = static_cast<char>(r.status);
}

/// False when `n` is not a sample record's size.
inline bool DecodeSample(const char* in, size_t n, SampleRecord* r) {
  if (n != kSampleRecordBytes) return false;
  std::memcpy(&r->seq, in + 0, 8);
  std::memcpy(&r->stamp_ns, in + 8, 8);
  std::memcpy(&r->vehicle_id, in + 16, 4);
  std::memcpy(&r->emitter_id, in + 20, 4);
  std::memcpy(&r->rssi_dbm, in + 24, 4);
  std::memcpy(&r->psi_rad, in + 28, 4);
  std::memcpy(&r->x_m, in + 32, 8);
  std::memcpy(&r->y_m, in + 40, 8);
  std::memcpy(&r->z_m, in + 48, 8);
  r->flags = static_cast<uint8_t>(in[56]);
  r->status = static_cast<SampleStatus>(in[57]);
  return true;
}

}  // namespace meshsense::io
