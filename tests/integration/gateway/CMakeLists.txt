# gateway integration tests.
