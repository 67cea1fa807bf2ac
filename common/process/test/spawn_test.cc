// Starting a child: environment, output files, exit codes, process groups and errors.
#include "common/process/spawn.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace meshsense::process {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class SpawnTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("spawn_test." + std::to_string(getpid()) + "." +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SpawnTest, OutputGoesToItsFilesAndTheEnvironmentIsOursPlusTheGivenVariables) {
  setenv("MESHSENSE_SPAWN_TEST_KEPT", "kept", 1);
  setenv("MESHSENSE_SPAWN_TEST_REPLACED", "old", 1);
  SpawnOptions o;
  o.env = {{"MESHSENSE_SPAWN_TEST_REPLACED", "new"}, {"MESHSENSE_SPAWN_TEST_ADDED", "added"}};
  o.stdout_path = (dir_ / "out").string();
  o.stderr_path = (dir_ / "err").string();
  const pid_t pid = Spawn({"/bin/sh", "-c",
                           "echo $MESHSENSE_SPAWN_TEST_KEPT $MESHSENSE_SPAWN_TEST_REPLACED "
                           "$MESHSENSE_SPAWN_TEST_ADDED; echo oops >&2; exit 4"},
                          o);
  EXPECT_EQ(WaitExit(pid, 10), 4);
  EXPECT_EQ(Read(dir_ / "out"), "kept new added\n");
  EXPECT_EQ(Read(dir_ / "err"), "oops\n");
  unsetenv("MESHSENSE_SPAWN_TEST_KEPT");
  unsetenv("MESHSENSE_SPAWN_TEST_REPLACED");
}

TEST_F(SpawnTest, OnePathForBothStreamsIsOneFileAndAppendKeepsWhatWasThere) {
  SpawnOptions o;
  o.stdout_path = o.stderr_path = (dir_ / "log").string();
  o.append = true;
  std::ofstream(dir_ / "log") << "before\n";
  EXPECT_EQ(WaitExit(Spawn({"/bin/sh", "-c", "echo a; echo b >&2"}, o), 10), 0);
  EXPECT_EQ(Read(dir_ / "log"), "before\na\nb\n");
  o.append = false;
  EXPECT_EQ(WaitExit(Spawn({"/bin/sh", "-c", "echo c"}, o), 10), 0);
  EXPECT_EQ(Read(dir_ / "log"), "c\n");
}

TEST_F(SpawnTest, ASignalEndsItWith128PlusTheSignalAndAGroupSignalReachesItsChildren) {
  SpawnOptions o;
  o.own_process_group = true;
  o.stdout_path = (dir_ / "out").string();
  // The shell starts a sleep of its own and waits: only a signal to the group ends both at once.
  const pid_t pid = Spawn({"/bin/sh", "-c", "sleep 60 & echo $!; wait"}, o);
  std::string child;
  for (int i = 0; i < 2000 && child.empty(); ++i) {  // until the shell has said its child's pid
    child = Read(dir_ / "out");
    if (child.empty()) usleep(5000);
  }
  ASSERT_FALSE(child.empty());
  EXPECT_EQ(getpgid(pid), pid);
  EXPECT_EQ(getpgid(std::stoi(child)), pid);
  kill(-pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid, 10), 128 + SIGTERM);
  EXPECT_EQ(WaitExit(pid, 0), -1);  // reaped: no longer our child
}

TEST_F(SpawnTest, AProgramThatCannotRunIsAnErrorAndAMissingPathIsFoundOnlyWithSearchPath) {
  EXPECT_THROW(Spawn({"/nonexistent/program"}), std::runtime_error);
  EXPECT_THROW(Spawn({"sh", "-c", "exit 0"}), std::runtime_error);  // not a path: no PATH search
  SpawnOptions o;
  o.search_path = true;
  EXPECT_EQ(WaitExit(Spawn({"sh", "-c", "exit 0"}, o), 10), 0);
  o.stdout_path = (dir_ / "no" / "such" / "file").string();
  try {
    Spawn({"/bin/true"}, o);
    FAIL() << "started with an output file that cannot be opened";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Spawn({}), std::runtime_error);
}

TEST_F(SpawnTest, WaitExitIsBoundedAndSaysWhenThePidIsNotOurChild) {
  const pid_t pid = Spawn({"/bin/sleep", "60"});
  const double t0 = MonotonicS();
  EXPECT_FALSE(WaitExit(pid, 0.05).has_value());
  EXPECT_LT(MonotonicS() - t0, 5.0);
  kill(pid, SIGKILL);
  EXPECT_EQ(WaitExit(pid, 10), 128 + SIGKILL);
  EXPECT_EQ(WaitExit(1, 0), -1);  // init is nobody's child here
}

}  // namespace
}  // namespace meshsense::process
