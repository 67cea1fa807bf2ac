#include "services/record/replay_node.h"

#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "common/util/clock.h"
#include "common/util/thread.h"
#include "services/record/record_core.h"

namespace meshsense::record {

void AddReplayFlags(CLI::App& app, ReplayFlags& f) {
  app.add_option("file", f.file, "MCAP recording (meshsense-record's)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--speed", f.speed, "recorded seconds per wall second (0: as fast as possible)")
      ->check(CLI::Range(0.0, 1000.0));
  app.add_flag_callback(
      "--fast", [&f] { f.speed = 0; }, "as fast as possible (--speed 0)");
  app.add_option("--topics", f.topics, "topics to replay, comma- or space-separated (default: all)")
      ->delimiter(',');
  app.add_option("--min-readers", f.min_readers,
                 "wait for this many matched readers on every topic before publishing")
      ->check(CLI::Range(0, 1000));
  app.add_option("--match-timeout", f.match_timeout_s, "longest wait for those readers [s]")
      ->check(CLI::Range(0.0, 600.0));
}

ReplayNode::ReplayNode(Service& s, const ReplayFlags& flags) : s_(s), flags_(flags) {
  {
    std::ifstream in(flags_.file, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    if (!in) throw std::runtime_error("cannot read " + flags_.file);
    bytes_ = ss.str();
  }
  try {
    reader_ = std::make_unique<mcap::Reader>(bytes_);
    reader_->ReadMessages({});  // every CRC and index checked before anything is published
  } catch (const mcap::FormatError& e) {
    throw std::runtime_error(flags_.file + ": " + e.what());
  }
  std::vector<std::string> known;
  for (const auto& t : dds::AllTopics()) known.push_back(t.name);
  const std::vector<std::string> topics = ParseTopics(flags_.topics, known);
  dds::DdsOptions raw_options = s.participant().options();
  raw_options.name += "-raw";
  raw_ = std::make_unique<dds::Participant>(raw_options);

  for (const auto& [id, ch] : reader_->channels()) {
    by_channel_[id] = nullptr;
    const dds::TopicInfo* t = dds::FindTopic(ch.topic);
    if (!t || std::find(topics.begin(), topics.end(), ch.topic) == topics.end()) continue;
    if (ch.message_encoding != "cdr") {
      spdlog::warn("channel {} ({}): encoding '{}', not replayed", id, ch.topic,
                   ch.message_encoding);
      continue;
    }
    auto m = ch.metadata.find("partition");
    std::string partition = m == ch.metadata.end() ? "" : m->second;
    if (t->per_node && partition.empty()) {
      partition = dds::NodePartition(s.node_id());
      spdlog::warn("channel {} ({}): no partition recorded, replayed in {}", id, ch.topic,
                   partition);
    }
    auto& w = writers_[{ch.topic, partition}];
    if (!w)
      w = std::make_unique<dds::Writer<dds::RawSample>>(*raw_,
                                                        dds::RawEndpoint(ch.topic, partition));
    by_channel_[id] = w.get();
  }
  for (const char* k : {"messages_replayed", "write_failures", "messages_skipped"})
    s.health().Counter(k);
  spdlog::info("replaying {} ({} messages) on {} writers at speed {}", flags_.file,
               reader_->statistics() ? reader_->statistics()->message_count : 0, writers_.size(),
               flags_.speed);
  thread_ = StartThread("replay", ThreadPolicy::kExit, [this] { Run(); });
}

ReplayNode::~ReplayNode() {
  Shutdown();
  by_channel_.clear();
  writers_.clear();  // writers before their participant
}

void ReplayNode::Shutdown() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void ReplayNode::Run() {
  // Discovery first: a sample published before its readers match is lost to them.
  const int64_t match_deadline = SteadyNowNs() + static_cast<int64_t>(flags_.match_timeout_s * 1e9);
  for (const auto& [key, w] : writers_)
    while (!stop_ && w->Matched() < flags_.min_readers && SteadyNowNs() < match_deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  for (const auto& [key, w] : writers_)
    if (w->Matched() < flags_.min_readers)
      spdlog::warn("{} in '{}': {} matched readers", key.first, key.second, w->Matched());

  ReplaySchedule schedule(flags_.speed, SteadyNowNs());
  dds::RawSample sample;
  auto& replayed = s_.health().Counter("messages_replayed");
  reader_->ReadMessages([&](const mcap::MessageView& m) {
    if (stop_) return;
    dds::Writer<dds::RawSample>* w = by_channel_[m.channel->id];
    if (!w) {
      s_.health().Counter("messages_skipped").fetch_add(1);
      return;
    }
    const int64_t due = schedule.DueNs(static_cast<int64_t>(m.log_time));
    for (int64_t now = SteadyNowNs(); now < due && !stop_; now = SteadyNowNs())
      std::this_thread::sleep_for(
          std::chrono::nanoseconds(std::min<int64_t>(due - now, 50'000'000)));
    sample.bytes.assign(m.data.begin(), m.data.end());
    if (w->Write(sample))
      replayed.fetch_add(1);
    else
      s_.health().Reject("write_failures", m.channel->topic + ": the middleware refused a sample");
  });
  // Reliable samples still in flight are delivered before the writers go.
  for (const auto& [key, w] : writers_) w->get()->wait_for_acknowledgments({5, 0});
  spdlog::info("replayed {} messages", replayed.load());
  s_.Stop();
}

}  // namespace meshsense::record
