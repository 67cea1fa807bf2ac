#include "services/record/record_node.h"

#include <spdlog/spdlog.h>

#include "common/util/clock.h"

using eprosima::fastrtps::types::ReturnCode_t;

namespace meshsense::record {

namespace fdds = eprosima::fastdds::dds;

namespace {
constexpr size_t kMaxCachedWriters = 1024;  // writers remembered per topic (a cache)
}  // namespace

using eprosima::fastrtps::rtps::GUID_t;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;

void AddRecordFlags(CLI::App& app, RecordFlags& f) {
  app.add_option("-o,--output", f.output, "MCAP file to write (default: record.output)");
  app.add_option("--topics", f.topics, "topics to record, comma- or space-separated (default: all)")
      ->delimiter(',');
}

void WriterPartitions::on_publisher_discovery(fdds::DomainParticipant*,
                                              WriterDiscoveryInfo&& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  const GUID_t guid = info.info.guid();
  if (info.status == WriterDiscoveryInfo::REMOVED_WRITER) {
    partitions_.erase(guid);
    return;
  }
  const auto names = info.info.m_qos.m_partition.names();
  partitions_[guid] = names.empty() ? "" : names.front();
}

bool WriterPartitions::Find(const GUID_t& writer, std::string* partition) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = partitions_.find(writer);
  if (it == partitions_.end()) return false;
  *partition = it->second;
  return true;
}

RecordNode::RecordNode(Service& s, const RecordFlags& flags) : s_(s) {
  const Config& c = s.section();
  path_ = flags.output.empty() ? c.Get<std::string>("output", "meshsense.mcap") : flags.output;
  mcap::WriterOptions o;
  o.compression = c.GetChoice("compression", "zstd", {"zstd", "none"});
  if (o.compression == "none") o.compression = "";
  o.zstd_level = c.GetInRange<int>("zstd_level", 3, 1, 19);
  o.chunk_size = c.GetInRange<uint64_t>("chunk_kib", 1024, 4, 65536) * 1024;
  o.library = std::string("meshsense-record ") + MESHSENSE_VERSION;
  const int depth = c.GetInRange<int>("min_depth", 4096, 1, 1 << 20);
  std::vector<std::string> known;
  for (const auto& t : dds::AllTopics()) known.push_back(t.name);
  std::vector<std::string> topics;
  try {
    topics = ParseTopics(flags.topics.empty() ? c.GetList<std::string>("topics", {}) : flags.topics,
                         known);
  } catch (const std::invalid_argument& e) {
    c.Fail("topics", e.what());
  }

  file_.open(path_, std::ios::binary | std::ios::trunc);
  if (!file_) throw std::runtime_error("cannot create " + path_);
  recorder_ = std::make_unique<Recorder>(file_, o);
  dds::DdsOptions raw_options = s.participant().options();
  raw_options.name += "-raw";
  raw_ = std::make_unique<dds::Participant>(raw_options);
  // Before any reader: writers discovered from here on are known by partition.
  raw_->get()->set_listener(&partitions_, fdds::StatusMask::none());
  for (const auto& name : topics) {
    auto sub = std::make_unique<Subscription>();
    sub->topic = dds::FindTopic(name);
    auto eo = dds::RawEndpoint(name, sub->topic->per_node ? dds::kAllNodesPartition : "");
    eo.min_depth = depth;
    sub->reader = std::make_unique<dds::Reader<dds::RawSample>>(*raw_, eo);
    Subscription* raw = sub.get();
    s.loop().OnData(*sub->reader, [this, raw](const dds::RawSample& sample, const auto& info) {
      OnSample(*raw, sample, info);
    });
    subs_.push_back(std::move(sub));
  }
  for (const char* k : {"messages_recorded", "bytes_written", "chunks_written", "unknown_partition",
                        "write_errors", "dds_samples_lost", "writers_matched"})
    s.health().Counter(k);
  s.loop().Every(s.clock(), 1.0, [this] { Report(); });
  spdlog::info("recording {} topics to {}", subs_.size(), path_);
}

RecordNode::~RecordNode() {
  raw_->get()->set_listener(nullptr);
  subs_.clear();  // readers before their participant
}

void RecordNode::OnSample(Subscription& sub, const dds::RawSample& sample,
                          const fdds::SampleInfo& info) {
  if (closed_) return;
  const int64_t log_ns = WallNowNs();
  const GUID_t writer = eprosima::fastrtps::rtps::iHandle2GUID(info.publication_handle);
  uint16_t channel;
  auto it = sub.channels.find(writer);
  if (it != sub.channels.end()) {
    channel = it->second;
  } else {
    std::string partition;
    const bool known = partitions_.Find(writer, &partition);
    if (!known && sub.topic->per_node)
      s_.health().Reject("unknown_partition",
                         sub.topic->name + " from a writer not yet discovered: partition unknown");
    channel = recorder_->Channel({sub.topic->name, sub.topic->type, sub.topic->idl, partition});
    // A cache of writer -> channel: restarted services come back as new writers, so over a
    // long recording it is emptied now and then (entries are found again from the partition).
    if (sub.channels.size() >= kMaxCachedWriters) sub.channels.clear();
    if (known) sub.channels.emplace(writer, channel);
  }
  try {
    recorder_->Write(channel, log_ns, info.source_timestamp.to_ns(), sample.bytes.data(),
                     sample.bytes.size());
    s_.health().Counter("messages_recorded").fetch_add(1, std::memory_order_relaxed);
  } catch (const std::exception& e) {
    s_.health().Reject("write_errors", std::string("cannot write ") + path_ + ": " + e.what());
  }
}

void RecordNode::Report() {
  s_.health().Set("bytes_written", recorder_->bytes_written());
  s_.health().Set("chunks_written", recorder_->statistics().chunk_count);
  uint64_t lost = 0, matched = 0;
  for (const auto& sub : subs_) {
    fdds::SampleLostStatus st;
    if (sub->reader->get()->get_sample_lost_status(st) == ReturnCode_t::RETCODE_OK)
      lost += static_cast<uint64_t>(st.total_count);
    // A best-effort reader drops what a writer sends before the reader has matched it: the
    // writers being recorded right now (a writer that sees the recorder may not be seen yet).
    fdds::SubscriptionMatchedStatus m;
    if (sub->reader->get()->get_subscription_matched_status(m) == ReturnCode_t::RETCODE_OK)
      matched += static_cast<uint64_t>(std::max(0, m.current_count));
  }
  s_.health().Set("dds_samples_lost", lost);
  s_.health().Set("writers_matched", matched);
}

void RecordNode::Shutdown() {
  if (closed_) return;
  closed_ = true;
  Report();
  try {
    recorder_->Close();
    file_.close();
    s_.health().Set("bytes_written", recorder_->bytes_written());
  } catch (const std::exception& e) {
    s_.health().Reject("write_errors", std::string("cannot close ") + path_ + ": " + e.what());
  }
  const auto& st = recorder_->statistics();
  spdlog::info("recorded {} messages on {} channels, {} chunks, {} bytes to {} ({} lost by DDS)",
               st.message_count, st.channel_count, st.chunk_count, recorder_->bytes_written(),
               path_, s_.health().Value("dds_samples_lost"));
}

}  // namespace meshsense::record
