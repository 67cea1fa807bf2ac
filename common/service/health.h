#pragma once
/// Service health: named counters (rejected inputs, restarts, queue depths, ...), a state, and a
/// log limiter so a steady-state loop counts bad input, logs it once per kind per interval and
/// drops it.

#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "common/util/log.h"
#include "meshsense/msg/health.h"

namespace meshsense {

/// The bound of ServiceHealth.counters (idl/health.idl): every counter a service has fits, the
/// last slot being `counters_overflow` should a service ever create more (then counted there).
inline constexpr size_t kMaxCounters = 256;

/// Counts one write to DDS: `ok` when the writer took the sample, else `failed`.
inline void CountWrite(bool written, std::atomic<uint64_t>& ok, std::atomic<uint64_t>& failed) {
  (written ? ok : failed).fetch_add(1, std::memory_order_relaxed);
}

class Health {
 public:
  /// A counter by name (cut to 31 characters), created at zero on first use. The reference is
  /// stable. Past kMaxCounters - 1 names, new names share `counters_overflow` (logged once).
  std::atomic<uint64_t>& Counter(const std::string& name);
  /// Increments counter `kind` and logs `message` (rate-limited per kind).
  void Reject(const std::string& kind, const std::string& message);
  /// Sets a gauge-like counter (queue depth, ...).
  void Set(const std::string& name, uint64_t value) { Counter(name).store(value); }
  void SetState(msg::ServiceState state, const std::string& detail = "");
  msg::ServiceState state() const;
  /// Snapshot of all counters in creation order.
  std::vector<std::pair<std::string, uint64_t>> Counters() const;
  /// Writes every counter into a ServiceHealth sample (all fit: see kMaxCounters).
  void FillCounters(msg::ServiceHealth* h) const;
  uint64_t Value(const std::string& name) const;
  std::string detail() const;

 private:
  mutable std::mutex mutex_;
  std::deque<std::pair<std::string, std::atomic<uint64_t>>> counters_;
  std::map<std::string, std::atomic<uint64_t>*> index_;
  msg::ServiceState state_ = msg::STATE_STARTING;
  std::string detail_;
  LogLimiter limiter_;
};

}  // namespace meshsense
