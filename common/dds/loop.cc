#include "common/dds/loop.h"

#include <algorithm>
#include <cmath>

namespace meshsense::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {
// The longest a wait may block: bounds stop latency and keeps the watchdog fed.
constexpr int64_t kMaxWaitNs = 100'000'000;
}  // namespace

Loop::Loop() { waitset_.attach_condition(stop_guard_); }

Loop::~Loop() {
  DetachAll();
  waitset_.detach_condition(stop_guard_);
}

void Loop::DetachAll() {
  for (auto& w : watched_) waitset_.detach_condition(*w.condition);
  watched_.clear();
  timers_.clear();
}

void Loop::Watch(fdds::Condition& condition, std::function<void()> handler) {
  watched_.push_back({&condition, std::move(handler), false});
  waitset_.attach_condition(condition);
}

void Loop::OnNotify(Notifier& notifier, std::function<void()> handler) {
  watched_.push_back({&notifier.condition(), std::move(handler), true});
  waitset_.attach_condition(notifier.condition());
}

void Loop::Every(const Clock& clock, double period_s, std::function<void()> handler) {
  timers_.push_back({&clock, period_s,
                     SteadyNowNs() + clock.ToWall(static_cast<int64_t>(period_s * 1e9)).count(),
                     std::move(handler)});
}

void Loop::Stop() {
  stop_requested_.store(true);
  stop_guard_.set_trigger_value(true);
}

void Loop::Run() {
  fdds::ConditionSeq active;
  while (!stop_requested_.load()) {
    int64_t now = SteadyNowNs();
    last_iteration_ns_.store(now);
    int64_t wait_ns = kMaxWaitNs;
    for (const auto& t : timers_)
      wait_ns = std::min(wait_ns, std::max<int64_t>(0, t.next_steady_ns - now));
    active.clear();
    if (wait_ns > 0) {
      eprosima::fastrtps::Duration_t timeout(static_cast<int32_t>(wait_ns / 1'000'000'000),
                                             static_cast<uint32_t>(wait_ns % 1'000'000'000));
      waitset_.wait(active, timeout);
    } else {
      waitset_.wait(active, eprosima::fastrtps::Duration_t(0, 0));
    }
    if (stop_requested_.load()) break;
    for (auto* c : active) {
      for (auto& w : watched_) {
        if (w.condition != c) continue;
        if (w.reset_guard) static_cast<fdds::GuardCondition*>(c)->set_trigger_value(false);
        w.handler();
      }
    }
    now = SteadyNowNs();
    for (auto& t : timers_) {
      if (now < t.next_steady_ns) continue;
      t.handler();
      const int64_t period =
          std::max<int64_t>(1'000, t.clock->ToWall(static_cast<int64_t>(t.period_s * 1e9)).count());
      t.next_steady_ns += period;
      if (t.next_steady_ns < now) t.next_steady_ns = now + period;  // fell behind: skip, no burst
    }
  }
  last_iteration_ns_.store(SteadyNowNs());
}

}  // namespace meshsense::dds
