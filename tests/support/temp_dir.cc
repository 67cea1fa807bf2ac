#include "tests/support/temp_dir.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

namespace meshsense::testing {
namespace {

// The directories this process made. Destroyed at exit, after the tests ran: a function-local
// static made on the first MakeTempDir, so after GoogleTest's own UnitTest instance and destroyed
// before it.
class Registry {
 public:
  void Add(const std::string& dir) {
    std::lock_guard<std::mutex> lock(mu_);
    dirs_.push_back(dir);
  }

  ~Registry() {
    if (getpid() != owner_) return;  // a forked child leaves its parent's directories alone
    const char* keep = std::getenv("MESHSENSE_KEEP_TEST_DIRS");
    const bool kept = (keep && *keep && std::string(keep) != "0") ||
                      !::testing::UnitTest::GetInstance()->Passed();
    for (const std::string& d : dirs_) {
      if (kept) {
        std::fprintf(stderr, "test directory kept: %s\n", d.c_str());
      } else {
        std::error_code ec;
        std::filesystem::remove_all(d, ec);
      }
    }
  }

 private:
  const pid_t owner_ = getpid();
  std::mutex mu_;
  std::vector<std::string> dirs_;
};

Registry& Dirs() {
  static Registry r;
  return r;
}

}  // namespace

std::string MakeTempDir(const std::string& tag) {
  std::string tmpl =
      (std::filesystem::temp_directory_path() / ("meshsense-" + tag + "-XXXXXX")).string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
  Dirs().Add(tmpl);
  return tmpl;
}

}  // namespace meshsense::testing
