// The supervisor that runs a mission's processes and a node's services: exit codes reported,
// restarts, logs, and a stop that escalates to SIGKILL. Real child processes (/bin/sh); every wait
// is on a child's exit, bounded in time.
#include "common/process/supervisor.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace meshsense::process {
namespace {

namespace fs = std::filesystem;

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("supervisor_test." + std::to_string(getpid()) + "." +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Polls until `done` holds or 10 s pass (the children exit within milliseconds).
  template <class F>
  bool PollUntil(Supervisor& sup, F done) {
    const double end = MonotonicS() + 10;
    while (!done() && MonotonicS() < end) {
      sup.Poll();
      usleep(5000);
    }
    return done();
  }
  std::string Read(const std::string& name) {
    std::ifstream in(dir_ / name);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path dir_;
};

TEST_F(SupervisorTest, AnExitIsReportedWithItsStatusAndNotRestartedWhenNotWanted) {
  Supervisor sup(dir_.string());
  std::map<std::string, int> exits;
  sup.on_exit = [&](const std::string& n, int code) { exits[n] = code; };
  sup.Start({"once", {"/bin/sh", "-c", "echo hello; exit 3"}, {}, false});
  ASSERT_TRUE(PollUntil(sup, [&] { return exits.count("once") > 0; }));
  EXPECT_EQ(exits["once"], 3);
  EXPECT_FALSE(sup.Running("once"));
  EXPECT_EQ(sup.restarts(), 0);
  EXPECT_EQ(Read("once.log"), "hello\n");
}

TEST_F(SupervisorTest, AProcessThatExitsIsRestartedWithItsEnvironment) {
  Supervisor sup(dir_.string());
  const std::string count = (dir_ / "runs").string();
  sup.Start(
      {"flaky", {"/bin/sh", "-c", "echo \"$TAG\" >> " + count + "; exit 1"}, {{"TAG", "x"}}, true});
  ASSERT_TRUE(PollUntil(sup, [&] { return sup.restarts() >= 1 && Read("runs").size() >= 4; }));
  EXPECT_EQ(Read("runs").substr(0, 4), "x\nx\n");
  EXPECT_GE(sup.RestartsByName().at("flaky"), 1);
}

TEST_F(SupervisorTest, StopAllTerminatesAndKillsWhatIgnoresTheTerminationSignal) {
  Supervisor sup(dir_.string());
  sup.Start({"polite", {"/bin/sh", "-c", "exec sleep 60"}, {}, true});
  // Ignored signals stay ignored across exec: neither the shell nor its sleep takes SIGTERM.
  const std::string ready = (dir_ / "ready").string();
  sup.Start(
      {"stubborn", {"/bin/sh", "-c", "trap '' TERM; : > " + ready + "; sleep 60; true"}, {}, true});
  // The signal must not arrive before the trap is set: wait for the shell to say it is.
  ASSERT_TRUE(PollUntil(sup, [&] { return fs::exists(ready); }));
  EXPECT_TRUE(sup.Running("polite"));
  EXPECT_TRUE(sup.Running("stubborn"));
  const double t0 = MonotonicS();
  EXPECT_EQ(sup.StopAll(0.5), 1);  // only the stubborn one needed SIGKILL
  EXPECT_LT(MonotonicS() - t0, 5.0);
  EXPECT_FALSE(sup.Running("polite"));
  EXPECT_FALSE(sup.Running("stubborn"));
  sup.Poll();  // nothing is restarted after a stop
  EXPECT_FALSE(sup.Running("polite"));
  EXPECT_EQ(sup.restarts(), 0);
}

TEST_F(SupervisorTest, AProgramThatCannotBeExecutedIsAnErrorNamingItAndItsReason) {
  Supervisor sup(dir_.string());
  try {
    sup.Start({"missing", {"/nonexistent/meshsense-nothing"}, {}, true});
    FAIL() << "started a program that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/meshsense-nothing"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  EXPECT_EQ(sup.started(), 0);
  // Not executable, found in PATH or not: the same.
  EXPECT_THROW(sup.Start({"dir", {dir_.string()}, {}, true}), std::runtime_error);
  EXPECT_THROW(sup.Start({"nameless", {"meshsense-no-such-program"}, {}, true}),
               std::runtime_error);
}

TEST_F(SupervisorTest, ALogThatCannotBeOpenedIsAnError) {
  Supervisor sup((dir_ / "no" / "such" / "dir").string());
  EXPECT_THROW(sup.Start({"x", {"/bin/true"}, {}, false}), std::runtime_error);
}

TEST_F(SupervisorTest, ALogIsAppendedToAcrossRestartsAndStdinIsEmpty) {
  Supervisor sup(dir_.string());
  int exits = 0;
  sup.on_exit = [&](const std::string&, int) { ++exits; };
  // `cat` reads stdin: from /dev/null it ends at once, with nothing to copy.
  sup.Start({"twice", {"/bin/sh", "-c", "cat; echo run"}, {}, true});
  ASSERT_TRUE(PollUntil(sup, [&] { return exits >= 2; }));
  sup.StopAll(1.0);
  EXPECT_EQ(Read("twice.log").substr(0, 8), "run\nrun\n");
}

TEST_F(SupervisorTest, WithoutALogDirectoryTheChildWritesWhereTheSupervisorDoes) {
  // Our stdout goes to a file for the duration: the child's "inherited" line must land in it.
  const std::string out = (dir_ / "stdout").string();
  fflush(stdout);
  const int saved = dup(1);
  FILE* f = fopen(out.c_str(), "w");
  ASSERT_NE(f, nullptr);
  dup2(fileno(f), 1);
  int code = -1;
  {
    Supervisor sup("");
    sup.on_exit = [&](const std::string&, int c) { code = c; };
    sup.Start({"inherit", {"/bin/sh", "-c", "echo inherited"}, {}, false});
    PollUntil(sup, [&] { return code >= 0; });
  }
  dup2(saved, 1);
  close(saved);
  fclose(f);
  EXPECT_EQ(code, 0);
  EXPECT_EQ(Read("stdout"), "inherited\n");
  EXPECT_FALSE(fs::exists(dir_ / "inherit.log"));
}

}  // namespace
}  // namespace meshsense::process
