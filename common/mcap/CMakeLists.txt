# mcap (issue 13): MCAP writer and reader written from the specification (no C++ MCAP library is
# packaged in Debian), zstd chunk compression (libzstd-dev). Pure: no DDS, no file I/O.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
meshsense_library(mcap
  SOURCES writer.cc reader.cc
  PUBLIC_DEPS meshsense::io
  PRIVATE_DEPS PkgConfig::ZSTD)

meshsense_test(mcap_test
  SOURCES test/mcap_test.cc
  DEPS meshsense::mcap
  LABELS unit)
