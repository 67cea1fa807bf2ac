// Benchmarks of the recorder's file side (issue 13): RssiMeasurement payloads, serialized by the
// generated type support as DDS carries them, into an MCAP file through record::Recorder
// (chunking, zstd, indexes, CRCs), and read back by mcap::Reader. items_per_second is messages/s;
// meshsense-record must keep up with 20,000/s (meshsense-ping --pipeline).
#include <benchmark/benchmark.h>

#include <random>
#include <sstream>
#include <streambuf>

#include "meshsense/msg/idl_text.h"
#include "meshsense/msg/measurementPubSubTypes.h"
#include "services/record/record_core.h"

namespace meshsense {
namespace {

// An ostream that counts and discards: the benchmark measures the writer, not the disk.
class NullBuffer : public std::streambuf {
 protected:
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
  int overflow(int c) override { return c; }
};

// 1024 distinct serialized RssiMeasurements of a plausible flight (seq, stamps, poses advance).
std::vector<std::string> Payloads() {
  msg::RssiMeasurementPubSubType type;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 3);
  std::vector<std::string> out;
  for (int i = 0; i < 1024; ++i) {
    msg::RssiMeasurement m;
    m.vehicle_id(1 + i % 3);
    m.node_id(m.vehicle_id());
    m.sample().seq(1000 + i);
    m.sample().stamp_ns(1'760'000'000'000'000'000LL + 500'000LL * i);
    m.sample().emitter_id(1 + i % 4);
    m.sample().rssi_dbm(static_cast<float>(-80 + noise(rng)));
    m.sample().pose().x_m(300 * std::cos(0.01 * i));
    m.sample().pose().y_m(300 * std::sin(0.01 * i));
    m.sample().pose().z_m(100 + noise(rng));
    m.sample().pose().psi_rad(static_cast<float>(0.01 * i));
    m.sample().flags(3);
    eprosima::fastrtps::rtps::SerializedPayload_t p(type.m_typeSize);
    type.serialize(&m, &p);
    out.emplace_back(reinterpret_cast<const char*>(p.data), p.length);
  }
  return out;
}

void BM_McapWrite(benchmark::State& state) {
  const auto payloads = Payloads();
  NullBuffer null;
  std::ostream out(&null);
  mcap::WriterOptions o;
  o.compression = state.range(0) == 0 ? "" : "zstd";
  o.zstd_level = static_cast<int>(state.range(0));
  record::Recorder r(out, o);
  uint16_t channels[3];
  for (int v = 0; v < 3; ++v)
    channels[v] = r.Channel({"RssiMeasurement", "meshsense::msg::RssiMeasurement",
                             msg::idl::k_measurement, "n" + std::to_string(v + 1)});
  int64_t t = 1'760'000'000'000'000'000LL;
  size_t i = 0;
  for (auto _ : state) {
    const std::string& p = payloads[i % payloads.size()];
    r.Write(channels[i % 3], t, t - 1000, reinterpret_cast<const uint8_t*>(p.data()), p.size());
    t += 50'000;
    ++i;
  }
  r.Close();
  state.SetItemsProcessed(static_cast<int64_t>(i));
  state.counters["file_bytes_per_msg"] =
      static_cast<double>(r.bytes_written()) / static_cast<double>(std::max<size_t>(i, 1));
  state.counters["payload_bytes"] = static_cast<double>(payloads[0].size());
}
// Arg: zstd level (0: uncompressed). meshsense-record's default is 3.
BENCHMARK(BM_McapWrite)->Arg(0)->Arg(1)->Arg(3);

void BM_McapRead(benchmark::State& state) {
  const auto payloads = Payloads();
  std::ostringstream out;
  {
    record::Recorder r(out, {});
    const uint16_t c = r.Channel(
        {"RssiMeasurement", "meshsense::msg::RssiMeasurement", msg::idl::k_measurement, "n1"});
    for (int i = 0; i < 100'000; ++i) {
      const std::string& p = payloads[i % payloads.size()];
      r.Write(c, 1000 + i, 1000 + i, reinterpret_cast<const uint8_t*>(p.data()), p.size());
    }
    r.Close();
  }
  const std::string file = out.str();
  uint64_t n = 0;
  for (auto _ : state) {
    mcap::Reader reader(file);
    n += reader.ReadMessages([](const mcap::MessageView& m) { benchmark::DoNotOptimize(m.data); });
  }
  state.SetItemsProcessed(static_cast<int64_t>(n));
}
BENCHMARK(BM_McapRead)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace meshsense
