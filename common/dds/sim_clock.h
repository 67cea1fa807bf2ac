#pragma once
/// A Clock that follows the simulator's SimClock topic (scaled time).

#include <memory>

#include "common/dds/endpoint.h"
#include "common/util/clock.h"

namespace meshsense::dds {

class SimClockFollower final : public Clock {
 public:
  explicit SimClockFollower(Participant& participant);
  int64_t NowNs() const override { return clock_.NowNs(); }
  double Speed() const override { return clock_.Speed(); }
  bool Valid() const override { return clock_.Valid(); }
  bool Running() const { return running_.load(); }

 private:
  FollowedClock clock_;
  std::atomic<bool> running_{false};
  Reader<msg::SimClock> reader_;
};

}  // namespace meshsense::dds
