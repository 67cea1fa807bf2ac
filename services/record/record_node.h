#pragma once
// meshsense-record: every topic of the domain (or a chosen list) to an MCAP file, as the raw
// payloads DDS carried (docs/operations.md, "Recording a flight").

#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "common/dds/raw.h"
#include "common/service/service.h"
#include "services/record/record_core.h"

namespace meshsense::record {

struct RecordFlags {
  std::string output;               ///< MCAP file (overrides record.output)
  std::vector<std::string> topics;  ///< empty: record.topics, else every topic
};

void AddRecordFlags(CLI::App& app, RecordFlags& f);

/// The partition of every discovered writer (DDS readers do not say which partition a sample was
/// written in; discovery does).
class WriterPartitions : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  /// False while the writer is not (yet) known.
  bool Find(const eprosima::fastrtps::rtps::GUID_t& writer, std::string* partition) const;

 private:
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GUID_t, std::string> partitions_;
};

class RecordNode final : public Node {
 public:
  RecordNode(Service& s, const RecordFlags& flags);
  ~RecordNode() override;
  void Shutdown() override;

 private:
  struct Subscription {
    const dds::TopicInfo* topic;
    std::unique_ptr<dds::Reader<dds::RawSample>> reader;
    std::map<eprosima::fastrtps::rtps::GUID_t, uint16_t> channels;  // by writer (a bounded cache)
  };
  void OnSample(Subscription& sub, const dds::RawSample& sample,
                const eprosima::fastdds::dds::SampleInfo& info);
  void Report();

  Service& s_;
  // Raw endpoints get a participant of their own: type names are registered once per
  // participant, and the service's own typed ServiceHealth writer must not get the raw type.
  std::unique_ptr<dds::Participant> raw_;
  std::string path_;
  std::ofstream file_;
  std::unique_ptr<Recorder> recorder_;
  WriterPartitions partitions_;
  std::vector<std::unique_ptr<Subscription>> subs_;
  bool closed_ = false;
};

}  // namespace meshsense::record
