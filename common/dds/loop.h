#pragma once
/// The service loop: one WaitSet over readers' data conditions, guard conditions (stop, and
/// notifications from I/O threads), and periodic timers in a Clock's time. Handlers run on the
/// loop's thread only, so service state needs no locks.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "common/dds/endpoint.h"
#include "common/util/clock.h"

namespace meshsense::dds {

/// A wake-up another thread can raise (e.g. a serial reader that queued lines).
class Notifier {
 public:
  void Notify() { guard_.set_trigger_value(true); }
  eprosima::fastdds::dds::GuardCondition& condition() { return guard_; }

 private:
  eprosima::fastdds::dds::GuardCondition guard_;
};

/// Blocks the calling thread until one condition triggers (request/response code, tools, tests).
class Waiter {
 public:
  explicit Waiter(eprosima::fastdds::dds::Condition& condition) : condition_(&condition) {
    waitset_.attach_condition(condition);
  }
  ~Waiter() { waitset_.detach_condition(*condition_); }
  /// True when the condition triggered within timeout_s.
  bool Wait(double timeout_s) {
    active_.clear();
    const int64_t ns = static_cast<int64_t>(timeout_s * 1e9);
    return waitset_.wait(active_, eprosima::fastrtps::Duration_t(
                                      static_cast<int32_t>(ns / 1'000'000'000),
                                      static_cast<uint32_t>(ns % 1'000'000'000))) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

 private:
  eprosima::fastdds::dds::Condition* condition_;
  eprosima::fastdds::dds::WaitSet waitset_;
  eprosima::fastdds::dds::ConditionSeq active_;
};

class Loop {
 public:
  Loop();
  ~Loop();
  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;

  /// Calls `handler` on the loop thread whenever `condition` triggers.
  void Watch(eprosima::fastdds::dds::Condition& condition, std::function<void()> handler);
  /// Calls `handler(sample, info)` for every sample the reader receives.
  template <class T, class F>
  void OnData(Reader<T>& reader, F&& handler) {
    Watch(reader.data_condition(), [&reader, h = std::forward<F>(handler)]() mutable {
      reader.TakeAll([&](const T& s, const typename Reader<T>::SampleInfo& i) { h(s, i); });
    });
  }
  /// Calls `handler` (on the loop thread) after each Notify(); the trigger is reset first.
  void OnNotify(Notifier& notifier, std::function<void()> handler);
  /// Calls `handler` every `period_s` of `clock`'s time (the first call one period from now).
  void Every(const Clock& clock, double period_s, std::function<void()> handler);

  /// Runs until Stop(). Returns immediately if Stop() was already called.
  void Run();
  /// Thread-safe; Run() returns within one wait slice.
  void Stop();
  /// Detaches every watched condition and drops the handlers and timers. Call before the objects
  /// that own the watched conditions (readers, notifiers) are destroyed.
  void DetachAll();
  bool stopping() const { return stop_requested_.load(); }
  /// Steady time [ns] of the last loop iteration (for the systemd watchdog).
  int64_t last_iteration_ns() const { return last_iteration_ns_.load(); }

 private:
  struct Timer {
    const Clock* clock;
    double period_s;
    int64_t next_steady_ns;
    std::function<void()> handler;
  };
  struct Watched {
    eprosima::fastdds::dds::Condition* condition;
    std::function<void()> handler;
    bool reset_guard;
  };
  eprosima::fastdds::dds::WaitSet waitset_;
  eprosima::fastdds::dds::GuardCondition stop_guard_;
  std::vector<Watched> watched_;
  std::vector<Timer> timers_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<int64_t> last_iteration_ns_{0};
};

}  // namespace meshsense::dds
