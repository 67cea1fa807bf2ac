// A service's threads (common/util/thread.h) under a real Service: an exception in a kRestart
// thread is counted and the service runs on; one in a kExit thread stops the loop and fails the
// service, which ServiceMain turns into exit status 1 (systemd restarts it).

#include <stdexcept>

#include <gtest/gtest.h>

#include "common/service/service.h"
#include "common/util/thread.h"

namespace meshsense {
namespace {

ServiceSpec Spec() {
  ServiceSpec spec;
  spec.name = "probe";
  spec.dds = false;
  return spec;
}

TEST(ServiceThreads, ARestartedThreadIsCountedAndTheServiceRunsOn) {
  Service s(Spec(), Config::Empty(), 0, "");
  int runs = 0;
  std::thread t = StartThread("worker", ThreadPolicy::kRestart, [&] {
    if (++runs < 3) throw std::runtime_error("bad step");
  });
  t.join();
  EXPECT_EQ(runs, 3);
  EXPECT_EQ(s.health().Value("thread_exceptions"), 2u);
  EXPECT_FALSE(s.failed());
}

TEST(ServiceThreads, AFatalThreadStopsTheLoopAndFailsTheService) {
  Service s(Spec(), Config::Empty(), 0, "");
  std::thread t = StartThread("reader", ThreadPolicy::kExit,
                              [] { throw std::runtime_error("device vanished"); });
  t.join();
  EXPECT_TRUE(s.failed());
  EXPECT_EQ(s.health().Value("thread_exceptions"), 1u);
  EXPECT_EQ(s.health().state(), msg::STATE_STOPPING);
  s.RunLoop();  // returns at once: the loop was stopped
}

TEST(ServiceThreads, AJobFailureReportedByItsThreadIsCounted) {
  Service s(Spec(), Config::Empty(), 0, "");
  ReportThreadException("fusion-batch", "emitter 3: out of memory");
  EXPECT_EQ(s.health().Value("thread_exceptions"), 1u);
  EXPECT_FALSE(s.failed());
}

}  // namespace
}  // namespace meshsense
