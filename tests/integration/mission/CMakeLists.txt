# mission integration tests.
