// libFuzzer target: the MCAP reader (common/mcap/reader.h), which meshsense-replay runs over files
// from the field. Any input either reads or throws mcap::FormatError; never a crash, a sanitizer
// report or a huge allocation (chunk sizes are capped). A file that reads is written again by our
// writer and must read back to the same messages.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/mcap/reader.h"
#include "common/mcap/writer.h"

namespace mcap = meshsense::mcap;

namespace {

void Check(bool ok) {
  if (!ok) std::abort();
}

struct Seen {
  std::string topic;
  uint64_t log_time, publish_time;
  std::string data;
  bool operator==(const Seen&) const = default;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view file(reinterpret_cast<const char*>(data), size);
  mcap::ReaderLimits limits;
  limits.max_chunk_bytes = 1 << 20;
  std::vector<Seen> seen;
  std::map<uint16_t, uint16_t> channel_map;
  std::ostringstream out;
  try {
    mcap::Reader r(file, limits);
    r.ReadMessages([&](const mcap::MessageView& m) {
      Check(m.channel != nullptr);
      seen.push_back({m.channel->topic, m.log_time, m.publish_time, std::string(m.data)});
    });
    // Written again by our writer (every channel under one schema), it reads back the same.
    mcap::WriterOptions o;
    o.chunk_size = 512;
    mcap::Writer w(out, o);
    const uint16_t schema = w.AddSchema("s", "omgidl", "");
    std::map<std::string, uint16_t> channels;
    for (const auto& s : seen) {
      auto it = channels.find(s.topic);
      if (it == channels.end())
        it = channels.emplace(s.topic, w.AddChannel(schema, s.topic, "cdr")).first;
      w.Write(it->second, s.log_time, s.publish_time, s.data.data(), s.data.size());
    }
    w.Close();
  } catch (const mcap::FormatError&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;  // our writer's limits (65,535 channels)
  }
  const std::string again = out.str();
  mcap::Reader r2(again, limits);
  std::vector<Seen> back;
  r2.ReadMessages([&](const mcap::MessageView& m) {
    back.push_back({m.channel->topic, m.log_time, m.publish_time, std::string(m.data)});
  });
  Check(back == seen);
  return 0;
}
