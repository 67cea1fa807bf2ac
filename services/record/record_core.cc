#include "services/record/record_core.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace meshsense::record {

uint16_t Recorder::Channel(const ChannelKey& key) {
  auto it = channels_.find({key.topic, key.partition});
  if (it != channels_.end()) return it->second;
  auto s = schemas_.find(key.type);
  if (s == schemas_.end())
    s = schemas_.emplace(key.type, writer_.AddSchema(key.type, "omgidl", std::string(key.idl)))
            .first;
  std::map<std::string, std::string> metadata;
  if (!key.partition.empty()) metadata["partition"] = key.partition;
  const uint16_t id = writer_.AddChannel(s->second, key.topic, "cdr", metadata);
  channels_[{key.topic, key.partition}] = id;
  return id;
}

void Recorder::Write(uint16_t channel, int64_t log_ns, int64_t publish_ns, const uint8_t* data,
                     size_t size) {
  writer_.Write(channel, static_cast<uint64_t>(std::max<int64_t>(0, log_ns)),
                static_cast<uint64_t>(std::max<int64_t>(0, publish_ns)), data, size);
}

std::vector<std::string> ParseTopics(const std::vector<std::string>& args,
                                     const std::vector<std::string>& known) {
  std::vector<std::string> out;
  for (const auto& arg : args) {
    std::string a = arg;
    std::replace(a.begin(), a.end(), ',', ' ');
    std::istringstream in(a);
    for (std::string t; in >> t;) {
      if (std::find(known.begin(), known.end(), t) == known.end())
        throw std::invalid_argument("unknown topic '" + t + "'");
      if (std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
    }
  }
  return out.empty() ? known : out;
}

int64_t ReplaySchedule::DueNs(int64_t log_ns) {
  if (!have_first_) {
    have_first_ = true;
    first_log_ns_ = log_ns;
  }
  if (speed_ <= 0) return start_;
  const double dt = static_cast<double>(std::max<int64_t>(0, log_ns - first_log_ns_)) / speed_;
  return start_ + static_cast<int64_t>(dt);
}

}  // namespace meshsense::record
