# protocol: pure codecs for the autopilot link (MAVLink 2 framing and messages, the meshsense CAN
# frame set) and WGS-84 <-> local-frame conversion. No I/O, no DDS, no clocks.
meshsense_library(protocol
  SOURCES mavlink.cc can_frames.cc geodetic.cc
  PUBLIC_DEPS PkgConfig::GEOGRAPHICLIB)

meshsense_test(mavlink_codec_test
  SOURCES test/mavlink_codec_test.cc
  DEPS meshsense::protocol
  LABELS unit)
meshsense_test(can_frames_test
  SOURCES test/can_frames_test.cc
  DEPS meshsense::protocol
  LABELS unit)
meshsense_test(geodetic_test
  SOURCES test/geodetic_test.cc
  DEPS meshsense::protocol
  LABELS unit)
target_compile_definitions(mavlink_codec_test PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_definitions(can_frames_test PRIVATE MESHSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
