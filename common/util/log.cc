#include "common/util/log.h"

#include <stdexcept>

#include <spdlog/sinks/stdout_sinks.h>

namespace meshsense {

void SetupLogging(const std::string& service, uint32_t node_id, const std::string& level) {
  auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw std::invalid_argument("unknown log level '" + level + "'");
  auto logger = spdlog::stderr_logger_mt(service + "/" + std::to_string(node_id));
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

void LogLimiter::Warn(const std::string& kind, const std::string& message) {
  const auto now = std::chrono::steady_clock::now();
  uint64_t suppressed = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Entry& e = entries_[kind];
    if (e.last.time_since_epoch().count() != 0 && now - e.last < interval_) {
      ++e.suppressed;
      return;
    }
    e.last = now;
    suppressed = e.suppressed;
    e.suppressed = 0;
  }
  if (suppressed > 0)
    spdlog::warn("{}: {} (and {} more since the last report)", kind, message, suppressed);
  else
    spdlog::warn("{}: {}", kind, message);
}

}  // namespace meshsense
