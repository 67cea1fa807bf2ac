"""What the soak scripts share: a list of named checks, each printed PASS or FAIL as it is made,
and the clean-up of their working directory."""

import os
import shutil


class Checks:
    def __init__(self):
        self.failures = []

    def __call__(self, ok, what):
        print(("PASS: " if ok else "FAIL: ") + what)
        if not ok:
            self.failures.append(what)

    def exit_code(self):
        return 1 if self.failures else 0

    def finish(self, work_dir):
        """The exit code. A run whose checks all passed removes work_dir (its logs, journals and
        report); a failed one keeps it, and so does any with MESHSENSE_KEEP_TEST_DIRS=1."""
        keep = os.environ.get("MESHSENSE_KEEP_TEST_DIRS", "0") not in ("", "0")
        if self.failures or keep:
            print(f"kept: {work_dir}")
        else:
            shutil.rmtree(work_dir, ignore_errors=True)
        return self.exit_code()
