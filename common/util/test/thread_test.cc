// RunGuarded / StartThread: an exception never escapes a thread; the handler hears of every one,
// kRestart runs the body again (until it returns or the owner stops), kExit ends the thread.

#include <atomic>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "common/util/thread.h"

namespace meshsense {
namespace {

struct Reports {
  std::vector<std::string> threads, whats;
  std::vector<bool> fatal;
};

class ThreadGuard : public ::testing::Test {
 protected:
  void SetUp() override {
    SetThreadFailureHandler([this](const std::string& t, const std::string& w, bool f) {
      reports_.threads.push_back(t);
      reports_.whats.push_back(w);
      reports_.fatal.push_back(f);
    });
  }
  void TearDown() override { SetThreadFailureHandler({}); }
  Reports reports_;
};

TEST_F(ThreadGuard, RestartRunsTheBodyAgainUntilItReturns) {
  int runs = 0;
  RunGuarded(
      "worker", ThreadPolicy::kRestart,
      [&] {
        if (++runs < 3) throw std::runtime_error("step " + std::to_string(runs) + " failed");
      },
      {}, 0.0);
  EXPECT_EQ(runs, 3);
  ASSERT_EQ(reports_.whats.size(), 2u);
  EXPECT_EQ(reports_.threads[0], "worker");
  EXPECT_EQ(reports_.whats[1], "step 2 failed");
  EXPECT_FALSE(reports_.fatal[0]);
  EXPECT_FALSE(reports_.fatal[1]);
}

TEST_F(ThreadGuard, RestartStopsWhenTheOwnerIsStopping) {
  int runs = 0;
  RunGuarded(
      "worker", ThreadPolicy::kRestart, [&] { ++runs, throw std::runtime_error("always"); },
      [&] { return runs >= 4; }, 0.0);
  EXPECT_EQ(runs, 4);
  EXPECT_EQ(reports_.whats.size(), 4u);
}

TEST_F(ThreadGuard, ExitReportsFatalOnceAndEndsTheThread) {
  int runs = 0;
  std::thread t = StartThread("reader", ThreadPolicy::kExit, [&] {
    ++runs;
    throw 42;  // not even a std::exception
  });
  t.join();
  EXPECT_EQ(runs, 1);
  ASSERT_EQ(reports_.fatal.size(), 1u);
  EXPECT_TRUE(reports_.fatal[0]);
  EXPECT_EQ(reports_.threads[0], "reader");
  EXPECT_EQ(reports_.whats[0], "an exception that is not a std::exception");
}

TEST_F(ThreadGuard, ABodyThatReturnsIsNotReported) {
  std::atomic<int> runs{0};
  std::thread t = StartThread("quiet", ThreadPolicy::kRestart, [&] { ++runs; });
  t.join();
  EXPECT_EQ(runs.load(), 1);
  EXPECT_TRUE(reports_.whats.empty());
}

}  // namespace
}  // namespace meshsense
