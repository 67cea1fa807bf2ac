# io: see the issue that builds it.
