# security integration tests.
