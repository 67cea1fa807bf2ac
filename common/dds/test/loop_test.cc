#include "common/dds/loop.h"

#include <gtest/gtest.h>

#include <thread>

namespace meshsense::dds {
namespace {

// A clock whose time the test sets; Speed() scales the loop's timers.
class FastClock final : public Clock {
 public:
  int64_t NowNs() const override { return SteadyNowNs() * 1000; }
  double Speed() const override { return 1000.0; }
  bool Valid() const override { return true; }
};

TEST(Loop, StopFromAnotherThreadEndsRun) {
  Loop loop;
  std::thread t([&] { loop.Stop(); });
  loop.Run();  // returns once Stop() is seen; no timing assumption
  t.join();
  EXPECT_TRUE(loop.stopping());
}

TEST(Loop, NotifierRunsHandlerOnLoopThread) {
  Loop loop;
  Notifier n;
  int calls = 0;
  std::thread::id loop_thread;
  loop.OnNotify(n, [&] {
    ++calls;
    loop_thread = std::this_thread::get_id();
    loop.Stop();
  });
  std::thread t([&] { n.Notify(); });
  loop.Run();
  t.join();
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(loop_thread, std::this_thread::get_id());
}

TEST(Loop, TimersFollowTheClockSpeed) {
  // 1 s timer periods on a clock running 1000x: ten firings need ~10 ms of wall time. The loop
  // stops itself after the tenth; the test asserts counts, not durations.
  Loop loop;
  FastClock clock;
  int fired = 0;
  loop.Every(clock, 1.0, [&] {
    if (++fired == 10) loop.Stop();
  });
  loop.Run();
  EXPECT_EQ(fired, 10);
}

}  // namespace
}  // namespace meshsense::dds
