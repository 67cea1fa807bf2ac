#pragma once
/// The one source of time for services: the system clock, or the simulator's clock (scaled time).
/// All stamps are int64 nanoseconds since the Unix epoch.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>

namespace meshsense {

/// Nanoseconds since the Unix epoch from the system clock.
int64_t WallNowNs();
/// Monotonic nanoseconds (CLOCK_MONOTONIC), for measuring intervals.
int64_t SteadyNowNs();

/// Time as a service sees it.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Current time [ns since epoch].
  virtual int64_t NowNs() const = 0;
  /// Clock seconds per wall second (1 for the system clock).
  virtual double Speed() const = 0;
  /// True once the clock has a time (a simulated clock waits for the first SimClock sample).
  virtual bool Valid() const = 0;
  /// The wall-clock duration that `clock_ns` of this clock's time takes to pass.
  std::chrono::nanoseconds ToWall(int64_t clock_ns) const;
  double NowS() const { return static_cast<double>(NowNs()) * 1e-9; }
};

class SystemClock final : public Clock {
 public:
  int64_t NowNs() const override { return WallNowNs(); }
  double Speed() const override { return 1.0; }
  bool Valid() const override { return true; }
};

/// Scaled time that follows reference samples (sim_ns true at local steady time steady_ns, running
/// at `speed`), extrapolated between samples. Never runs backwards: a late sample that would move
/// time back is absorbed by holding time until it catches up. Thread-safe.
class FollowedClock final : public Clock {
 public:
  /// Applies a reference sample received at local steady time `steady_ns`.
  void Update(int64_t sim_ns, double speed, bool running, int64_t steady_ns);
  int64_t NowNs() const override { return NowAt(SteadyNowNs()); }
  /// The time at local steady time `steady_ns` (for tests).
  int64_t NowAt(int64_t steady_ns) const;
  double Speed() const override;
  bool Valid() const override;

 private:
  mutable std::mutex mutex_;
  bool valid_ = false;
  bool running_ = false;
  int64_t ref_sim_ns_ = 0;
  int64_t ref_steady_ns_ = 0;
  double speed_ = 1.0;
  mutable int64_t last_returned_ = 0;
};

}  // namespace meshsense
