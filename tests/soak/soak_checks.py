"""What the soak scripts share: a list of named checks, each printed PASS or FAIL as it is made."""


class Checks:
    def __init__(self):
        self.failures = []

    def __call__(self, ok, what):
        print(("PASS: " if ok else "FAIL: ") + what)
        if not ok:
            self.failures.append(what)

    def exit_code(self):
        return 1 if self.failures else 0
