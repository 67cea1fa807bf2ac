#pragma once
// Shared by the DDS-sample fuzz targets (fuzz_<type>.cc) and their seed writer (dds_seeds.cc).
//
// An input is a list of records { u8 op, u16 length (little-endian), length bytes }: each record's
// bytes are a serialized sample (CDR with its 4-byte encapsulation header, what a DataReader
// receives), deserialised with the generated PubSubType exactly as the middleware would, then
// given to the consumer's real handling code (validation first). `op` drives the consumer's
// clock and periodic calls (kOpAdvance: low 4 bits x 100 ms; kOpTick: run the consumer's timers).

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

namespace meshsense::fuzz {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kT0 = 1'700'000'000 * kS;
constexpr uint8_t kOpAdvanceMask = 0x0F;
constexpr uint8_t kOpTick = 0x10;
constexpr int kMaxRecords = 64;

inline void Check(bool ok) {
  if (!ok) std::abort();
}

/// Deserialises one sample as a DataReader would; false when the bytes are not a sample of T.
/// Fast CDR throws more than the NotEnoughMemoryException the generated code catches (a bool
/// byte other than 0/1 is a BadParamException): any exception is a malformed sample.
template <class PubSub, class T>
bool FromCdr(const uint8_t* data, size_t size, T* out) {
  if (size < 4) return false;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<uint32_t>(size);
  PubSub type;
  try {
    return type.deserialize(&payload, out);
  } catch (const std::exception&) {
    return false;
  }
}

/// Calls f(op, sample) for every record whose bytes deserialise to a T, and f(op, nullptr) for
/// the others (their op still advances the clock).
template <class PubSub, class T, class F>
void ForEachRecord(const uint8_t* data, size_t size, F&& f) {
  size_t i = 0;
  for (int n = 0; n < kMaxRecords && i + 3 <= size; ++n) {
    const uint8_t op = data[i];
    const size_t len = std::min<size_t>(data[i + 1] | (size_t{data[i + 2]} << 8), size - i - 3);
    i += 3;
    T sample;
    if (FromCdr<PubSub>(data + i, len, &sample))
      f(op, &sample);
    else
      f(op, static_cast<const T*>(nullptr));
    i += len;
  }
}

/// The consumers' clocks while records are fed: the service clock and steady time [ns].
struct Clocks {
  int64_t now = kT0;
  int64_t steady = kS;
  void Advance(int64_t dt) {
    now += dt;
    steady += dt;
  }
};

/// ForEachRecord with time: each record's op first advances the clocks, then
/// f(sample or nullptr, clocks, tick) runs. Returns the clocks at the end.
template <class PubSub, class T, class F>
Clocks ForEachTimed(const uint8_t* data, size_t size, F&& f) {
  Clocks c;
  ForEachRecord<PubSub, T>(data, size, [&](uint8_t op, const T* sample) {
    c.Advance((op & kOpAdvanceMask) * kS / 10);
    f(sample, static_cast<const Clocks&>(c), (op & kOpTick) != 0);
  });
  return c;
}

/// Builds an input from (op, sample) records (the seed writer).
class Records {
 public:
  template <class PubSub, class T>
  Records& Add(uint8_t op, T sample) {
    PubSub type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        type.getSerializedSizeProvider(&sample)());
    Check(type.serialize(&sample, &payload));
    bytes_.push_back(op);
    bytes_.push_back(static_cast<uint8_t>(payload.length & 0xFF));
    bytes_.push_back(static_cast<uint8_t>(payload.length >> 8));
    bytes_.insert(bytes_.end(), payload.data, payload.data + payload.length);
    return *this;
  }
  void Write(const std::string& path) const {
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes_.data()),
               static_cast<std::streamsize>(bytes_.size()));
  }

 private:
  std::vector<uint8_t> bytes_;
};

/// For LLVMFuzzerInitialize: with MESHSENSE_FUZZ_WRITE_SEEDS=DIR set, write(DIR) writes the
/// target's seed inputs and the process exits (run_fuzzer.cmake calls it before each run).
template <class F>
void MaybeWriteSeeds(F&& write) {
  const char* dir = std::getenv("MESHSENSE_FUZZ_WRITE_SEEDS");
  if (!dir || !*dir) return;
  write(std::string(dir) + "/");
  std::exit(0);
}

/// A per-process file on tmpfs when there is one (journals of the cores under test).
inline std::string TempPath(const char* tag) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (tmp && *tmp ? tmp : "/tmp");
  return dir + "/meshsense-fuzz-" + tag + "-" + std::to_string(getpid()) + ".journal";
}

}  // namespace meshsense::fuzz
