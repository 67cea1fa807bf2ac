#include "common/dds/sim_clock.h"

namespace meshsense::dds {

SimClockFollower::SimClockFollower(Participant& participant) : reader_(participant) {
  reader_.SetListener([this](Reader<msg::SimClock>& r) {
    msg::SimClock s;
    while (r.Take(s)) {
      clock_.Update(s.sim_ns(), s.speed(), s.running(), SteadyNowNs());
      running_.store(s.running());
    }
  });
}

}  // namespace meshsense::dds
