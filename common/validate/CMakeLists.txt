# Validation of every DDS input (docs/topics.md, "Validation"): pure functions over the generated
# message types (no DDS endpoints), used by every consumer and by the fuzz targets.
meshsense_library(validate
  SOURCES validate.cc
  PUBLIC_DEPS meshsense::msg Eigen3::Eigen)

meshsense_test(validate_test
  SOURCES test/validate_test.cc
  DEPS meshsense::validate
  LABELS unit)
