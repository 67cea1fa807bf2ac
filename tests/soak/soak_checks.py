"""What the soak scripts share: a list of named checks, each printed PASS or FAIL as it is made,
and the clean-up of their working directory (tests/support/work_dir.py)."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import work_dir  # noqa: E402


class Checks:
    def __init__(self):
        self.failures = []

    def __call__(self, ok, what):
        print(("PASS: " if ok else "FAIL: ") + what)
        if not ok:
            self.failures.append(what)

    def exit_code(self):
        return 1 if self.failures else 0

    def finish(self, directory):
        """The exit code, after work_dir.finish: a run whose checks all passed removes its
        directory (logs, journals, report), a failed one keeps it."""
        work_dir.finish(directory, bool(self.failures))
        return self.exit_code()
