// A test binary's temporary directories are removed when its tests pass and kept when one fails
// (tests/support/temp_dir.h), checked on a real probe binary.
#include "tests/support/temp_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

// Runs the probe; returns the directory it printed and its exit status.
std::pair<std::string, int> RunProbe(std::map<std::string, std::string> env) {
  Process p({TEMP_DIR_PROBE}, std::move(env));
  const auto rc = p.Wait(60);
  EXPECT_TRUE(rc.has_value()) << "probe did not exit";
  const std::string out = p.Stdout();
  const auto at = out.find("DIR ");
  EXPECT_NE(at, std::string::npos) << out;
  if (at == std::string::npos) return {"", rc.value_or(-1)};
  return {out.substr(at + 4, out.find('\n', at) - at - 4), rc.value_or(-1)};
}

TEST(TempDir, RemovedWhenTheTestsPassed) {
  const auto [dir, rc] = RunProbe({{"MESHSENSE_KEEP_TEST_DIRS", "0"}});
  EXPECT_EQ(rc, 0);
  ASSERT_FALSE(dir.empty());
  EXPECT_FALSE(std::filesystem::exists(dir)) << dir << " left behind";
}

TEST(TempDir, KeptWhenATestFailed) {
  const auto [dir, rc] =
      RunProbe({{"TEMP_DIR_PROBE_FAIL", "1"}, {"MESHSENSE_KEEP_TEST_DIRS", "0"}});
  EXPECT_NE(rc, 0);
  ASSERT_FALSE(dir.empty());
  EXPECT_TRUE(std::filesystem::exists(dir + "/log")) << dir << " removed although its test failed";
  std::filesystem::remove_all(dir);
}

TEST(TempDir, KeptOnRequest) {
  const auto [dir, rc] = RunProbe({{"MESHSENSE_KEEP_TEST_DIRS", "1"}});
  EXPECT_EQ(rc, 0);
  ASSERT_FALSE(dir.empty());
  EXPECT_TRUE(std::filesystem::exists(dir + "/log")) << dir;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace meshsense::testing
