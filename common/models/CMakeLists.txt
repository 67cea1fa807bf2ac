# Models of the thesis (ch. 2.2): sensing, communication, vehicle. Eigen only; no DDS, no I/O.
meshsense_library(models
  SOURCES rssi.cc bearing.cc link.cc unicycle.cc
  PUBLIC_DEPS Eigen3::Eigen)

meshsense_test(models_test
  SOURCES test/rssi_test.cc test/link_test.cc test/unicycle_test.cc test/bearing_test.cc
  DEPS meshsense::models
  LABELS unit)
