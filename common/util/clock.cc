#include "common/util/clock.h"

#include <algorithm>
#include <cmath>
#include <ctime>

namespace meshsense {

int64_t WallNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

int64_t SteadyNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::chrono::nanoseconds Clock::ToWall(int64_t clock_ns) const {
  const double s = std::max(Speed(), 1e-6);
  return std::chrono::nanoseconds(
      static_cast<int64_t>(std::llround(static_cast<double>(clock_ns) / s)));
}

void FollowedClock::Update(int64_t sim_ns, double speed, bool running, int64_t steady_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  ref_sim_ns_ = sim_ns;
  ref_steady_ns_ = steady_ns;
  speed_ = speed > 0 ? speed : 1.0;
  running_ = running;
  valid_ = true;
}

int64_t FollowedClock::NowAt(int64_t steady_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!valid_) return 0;
  int64_t t = ref_sim_ns_;
  if (running_) {
    const double dt = static_cast<double>(steady_ns - ref_steady_ns_) * speed_;
    t += static_cast<int64_t>(std::llround(std::max(dt, 0.0)));
  }
  // Monotonic: hold time rather than step back when a sample arrives "early".
  if (t < last_returned_) t = last_returned_;
  last_returned_ = t;
  return t;
}

double FollowedClock::Speed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return speed_;
}

bool FollowedClock::Valid() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return valid_;
}

}  // namespace meshsense
