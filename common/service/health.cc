#include "common/service/health.h"

#include <spdlog/spdlog.h>

namespace meshsense {

std::atomic<uint64_t>& Health::Counter(const std::string& name) {
  std::string key = name.substr(0, 31);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(key);
  if (it != index_.end()) return *it->second;
  if (counters_.size() + 1 >= kMaxCounters && key != "counters_overflow") {
    // One slot is kept for the overflow counter itself; the names past it all count there.
    if (!index_.count("counters_overflow"))
      spdlog::error("more than {} counters: '{}' and later ones are counted in counters_overflow",
                    kMaxCounters - 1, key);
    key = "counters_overflow";
    it = index_.find(key);
    if (it != index_.end()) return *it->second;
  }
  counters_.emplace_back(std::piecewise_construct, std::forward_as_tuple(key),
                         std::forward_as_tuple(0));
  index_[key] = &counters_.back().second;
  return counters_.back().second;
}

void Health::FillCounters(msg::ServiceHealth* h) const {
  std::lock_guard<std::mutex> lock(mutex_);
  h->counters().clear();
  h->counters().reserve(counters_.size());
  for (const auto& [name, value] : counters_) {
    msg::Counter c;
    c.name(name);
    c.value(value.load(std::memory_order_relaxed));
    h->counters().push_back(std::move(c));
  }
}

void Health::Reject(const std::string& kind, const std::string& message) {
  Counter(kind).fetch_add(1, std::memory_order_relaxed);
  limiter_.Warn(kind, message);
}

void Health::SetState(msg::ServiceState state, const std::string& detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  state_ = state;
  detail_ = detail;
}

msg::ServiceState Health::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

std::string Health::detail() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return detail_;
}

std::vector<std::pair<std::string, uint64_t>> Health::Counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::pair<std::string, uint64_t>> out;
  out.reserve(counters_.size());
  for (const auto& c : counters_) out.emplace_back(c.first, c.second.load());
  return out;
}

uint64_t Health::Value(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(name.substr(0, 31));
  return it == index_.end() ? 0 : it->second->load();
}

}  // namespace meshsense
