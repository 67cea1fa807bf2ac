// Run by temp_dir_test (not by CTest itself): one test that makes a temporary directory, writes a
// file into it and prints its path; it fails when TEMP_DIR_PROBE_FAIL is set.
#include <cstdlib>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "tests/support/temp_dir.h"

TEST(TempDirProbe, MakesADirectory) {
  const std::string dir = meshsense::testing::MakeTempDir("probe-dir");
  std::ofstream(dir + "/log") << "what a failed test would want read\n";
  std::cout << "DIR " << dir << std::endl;
  if (std::getenv("TEMP_DIR_PROBE_FAIL")) FAIL() << "failing on purpose";
}
