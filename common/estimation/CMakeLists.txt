# estimation: see the issue that builds it.
