# Integration (several real processes) and soak tests; unit tests live beside the code.
meshsense_library(test_support
  SOURCES support/process.cc
  PUBLIC_DEPS Threads::Threads)
add_subdirectory(integration)
