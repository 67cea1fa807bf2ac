#pragma once
// Temporary directories for tests. Each is removed, with everything in it, when the test binary
// exits after its tests passed, so a suite run leaves nothing behind in $TMPDIR. When a test
// failed they are kept, and named on stderr, so its logs and journals can be read.

#include <string>

namespace meshsense::testing {

/// A fresh empty directory $TMPDIR/meshsense-<tag>-XXXXXX, removed at exit as above.
/// MESHSENSE_KEEP_TEST_DIRS=1 keeps every one, passed or not.
std::string MakeTempDir(const std::string& tag);

}  // namespace meshsense::testing
