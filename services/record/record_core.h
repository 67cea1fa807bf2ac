#pragma once
// meshsense-record's logic, free of DDS: one MCAP channel per (topic, partition) with the topic's
// IDL as an `omgidl` schema (one per type) and `cdr` messages holding the raw serialized payload,
// and the replay schedule (when to publish a recorded message at a given speed).

#include <cstdint>
#include <map>
#include <ostream>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/mcap/reader.h"
#include "common/mcap/writer.h"

namespace meshsense::record {

/// What a channel is: the DDS topic, its IDL type and the IDL text, and the partition the
/// samples were written in ("" = default partition; per-node topics "n<node>").
struct ChannelKey {
  std::string topic;
  std::string type;  ///< "meshsense::msg::VehicleState": the MCAP schema name
  std::string_view idl;
  std::string partition;
};

class Recorder {
 public:
  Recorder(std::ostream& out, const mcap::WriterOptions& options) : writer_(out, options) {}
  /// The channel of `key`, created (with its schema) on first use.
  uint16_t Channel(const ChannelKey& key);
  /// Records one payload (times in ns since the epoch).
  void Write(uint16_t channel, int64_t log_ns, int64_t publish_ns, const uint8_t* data,
             size_t size);
  void Close() { writer_.Close(); }
  const mcap::Statistics& statistics() const { return writer_.statistics(); }
  uint64_t bytes_written() const { return writer_.bytes_written(); }

 private:
  mcap::Writer writer_;
  std::map<std::string, uint16_t> schemas_;
  std::map<std::pair<std::string, std::string>, uint16_t> channels_;
};

/// Splits "A,B C" into topic names; throws std::invalid_argument naming one that is not in
/// `known`. Empty input: every known topic.
std::vector<std::string> ParseTopics(const std::vector<std::string>& args,
                                     const std::vector<std::string>& known);

/// Replay timing: message i is due at start + (log_time_i - log_time_0) / speed of steady time;
/// speed 0 means as fast as possible (always due).
class ReplaySchedule {
 public:
  ReplaySchedule(double speed, int64_t start_steady_ns) : speed_(speed), start_(start_steady_ns) {}
  /// Steady time [ns] at which a message logged at `log_ns` is due.
  int64_t DueNs(int64_t log_ns);

 private:
  double speed_;
  int64_t start_;
  bool have_first_ = false;
  int64_t first_log_ns_ = 0;
};

}  // namespace meshsense::record
