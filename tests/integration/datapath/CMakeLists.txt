# datapath integration tests.
