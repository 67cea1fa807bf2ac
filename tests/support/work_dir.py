"""A Python test's working directory, cleaned up as tests/support/temp_dir.h does for the C++
tests: removed when the test passed, kept and named when it failed or when
MESHSENSE_KEEP_TEST_DIRS=1 (the long soaks set it: their soak.json is their result)."""

import os
import shutil


def keep_all():
    return os.environ.get("MESHSENSE_KEEP_TEST_DIRS", "0") not in ("", "0")


def finish(work_dir, failed):
    """Removes work_dir unless the test failed or keep_all(); says where it is when kept."""
    if failed or keep_all():
        print(f"kept: {work_dir}")
    else:
        shutil.rmtree(work_dir, ignore_errors=True)
