#pragma once
/// Logging (spdlog to stderr) and a limiter that logs each kind of problem at most once per
/// interval, for steady-state loops that must count bad input without flooding the log.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <unordered_map>

#include <spdlog/spdlog.h>

namespace meshsense {

/// Sets the default logger: stderr, "[time] [service/node] [level] message", level by name
/// ("trace".."off"). Throws std::invalid_argument on an unknown level.
void SetupLogging(const std::string& service, uint32_t node_id, const std::string& level);

/// Logs a message of a given kind at most once per interval; counts the ones it held back.
class LogLimiter {
 public:
  explicit LogLimiter(std::chrono::steady_clock::duration interval = std::chrono::seconds(5))
      : interval_(interval) {}
  /// Logs `message` at warn level unless `kind` was logged within the interval.
  void Warn(const std::string& kind, const std::string& message);

 private:
  struct Entry {
    std::chrono::steady_clock::time_point last{};
    uint64_t suppressed = 0;
  };
  std::chrono::steady_clock::duration interval_;
  std::mutex mutex_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace meshsense
