# planning: see the issue that builds it.
