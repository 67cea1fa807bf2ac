#pragma once
// meshsense-replay: publishes an MCAP recording (meshsense-record's) back onto a DDS domain, raw
// payloads in their original partitions, with the original timing scaled by --speed (0: as fast
// as possible), then exits (docs/operations.md, "Replaying a recording").

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/raw.h"
#include "common/mcap/reader.h"
#include "common/service/service.h"

namespace meshsense::record {

struct ReplayFlags {
  std::string file;
  double speed = 1.0;  ///< recorded seconds per wall second; 0 = as fast as possible
  std::vector<std::string> topics;
  int min_readers = 1;           ///< wait for this many matched readers per writer ...
  double match_timeout_s = 5.0;  ///< ... at most this long before publishing
};

void AddReplayFlags(CLI::App& app, ReplayFlags& f);

class ReplayNode final : public Node {
 public:
  ReplayNode(Service& s, const ReplayFlags& flags);
  ~ReplayNode() override;
  void Shutdown() override;

 private:
  void Run();

  Service& s_;
  ReplayFlags flags_;
  std::unique_ptr<dds::Participant> raw_;  // raw types apart from the typed ServiceHealth writer
  std::string bytes_;
  std::unique_ptr<mcap::Reader> reader_;
  std::map<std::pair<std::string, std::string>, std::unique_ptr<dds::Writer<dds::RawSample>>>
      writers_;                                                  // by (topic, partition)
  std::map<uint16_t, dds::Writer<dds::RawSample>*> by_channel_;  // nullptr: not replayed
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace meshsense::record
