# The libFuzzer build: a small CMake project of its own, configured by ../CMakeLists.txt (an
# ExternalProject of the main build) with clang++. It compiles only the sources each target needs,
# with -fsanitize=fuzzer,address,undefined, into one binary per target.
cmake_minimum_required(VERSION 3.25)
project(meshsense_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# MESHSENSE_SOURCE_DIR: the repository; MESHSENSE_GEN_DIR: the main build's fastddsgen output
# (idl/gen), for the fusion target's msg::RssiSample.
if(NOT MESHSENSE_SOURCE_DIR OR NOT MESHSENSE_GEN_DIR)
  message(FATAL_ERROR "configure through tests/fuzz/CMakeLists.txt (MESHSENSE_SOURCE_DIR, MESHSENSE_GEN_DIR)")
endif()
set(S ${MESHSENSE_SOURCE_DIR})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Ceres REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)

# Fuzzing flags: coverage-guided, address + undefined behaviour checks, every UB report fatal.
set(FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
               -fno-omit-frame-pointer -g -O1)

# fuzz_target(NAME SOURCES ... LIBS ...): binary NAME in this build's bin/.
function(fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${S})
  target_compile_options(${name} PRIVATE ${FUZZ_FLAGS} -Wall -Wextra)
  target_link_options(${name} PRIVATE ${FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

set(MODELS ${S}/common/models/rssi.cc ${S}/common/models/bearing.cc ${S}/common/models/link.cc
           ${S}/common/models/unicycle.cc)

fuzz_target(fuzz_receiver_line
  SOURCES ${S}/tests/fuzz/targets/fuzz_receiver_line.cc ${S}/common/receiver/line.cc ${MODELS}
  LIBS Eigen3::Eigen)
fuzz_target(fuzz_mavlink
  SOURCES ${S}/tests/fuzz/targets/fuzz_mavlink.cc ${S}/common/protocol/mavlink.cc)
fuzz_target(fuzz_can_frame
  SOURCES ${S}/tests/fuzz/targets/fuzz_can_frame.cc ${S}/common/protocol/can_frames.cc
          ${S}/common/protocol/mavlink.cc)
fuzz_target(fuzz_config
  SOURCES ${S}/tests/fuzz/targets/fuzz_config.cc ${S}/common/util/config.cc
  LIBS yaml-cpp)
fuzz_target(fuzz_scenario
  SOURCES ${S}/tests/fuzz/targets/fuzz_scenario.cc ${S}/services/sim/scenario.cc
          ${S}/common/util/config.cc ${S}/common/protocol/geodetic.cc ${MODELS}
  LIBS yaml-cpp Eigen3::Eigen PkgConfig::GEOGRAPHICLIB)

set(GEN ${MESHSENSE_GEN_DIR}/meshsense/msg)

# DDS samples (docs/fuzzing.md, "DDS samples"): one target per topic type a service reads. Each
# deserialises its input with the generated PubSubType, as a DataReader does, and hands the samples
# to the consumers' real handling code (common/validate first). The consumers are compiled once, in
# a library the targets share. With MESHSENSE_FUZZ_WRITE_SEEDS=DIR a target writes its seed inputs
# (valid samples, serialized) into DIR and exits: run_fuzzer.cmake does that before each run, so the
# seeds always match the IDL.
set(MSG_SOURCES)
foreach(idl types vehicle measurement estimate mesh health)
  list(APPEND MSG_SOURCES ${GEN}/${idl}.cxx ${GEN}/${idl}PubSubTypes.cxx)
endforeach()
set_source_files_properties(${MSG_SOURCES} PROPERTIES COMPILE_OPTIONS -w)
add_library(fuzz_consumers STATIC
  ${MSG_SOURCES}
  ${S}/common/validate/validate.cc
  ${S}/common/service/health.cc ${S}/common/util/log.cc ${S}/common/util/thread.cc
  ${S}/services/planner/planner_core.cc ${S}/services/planner/planner_scenario.cc
  ${S}/services/planner/planner_inputs.cc
  ${S}/common/planning/scenario.cc ${S}/common/planning/utility.cc
  ${S}/common/planning/utility_kernel.cc ${S}/common/planning/utility_reference.cc
  ${S}/common/planning/full_mi.cc ${S}/common/planning/ga.cc ${S}/common/planning/planner.cc
  ${S}/common/planning/centralised.cc
  ${S}/common/planning/roles.cc
  ${S}/services/gateway/gateway_core.cc
  ${S}/services/fusion/fusion_core.cc ${S}/services/fusion/seq_set.cc
  ${S}/common/estimation/estimator.cc ${S}/common/estimation/ukf.cc
  ${S}/common/estimation/gaussian_sum.cc
  ${S}/common/io/journal.cc ${S}/common/io/journal_format.cc ${S}/common/io/journal_recover.cc
  ${S}/common/io/crc32c.cc
  ${S}/services/ingest/ingest_core.cc ${S}/services/ingest/pose_buffer.cc
  ${S}/common/receiver/line.cc
  ${S}/services/linkmon/linkmon_core.cc ${S}/common/mesh/delivery.cc ${S}/common/mesh/link_fit.cc
  ${MODELS})
target_include_directories(fuzz_consumers PUBLIC ${S} ${MESHSENSE_GEN_DIR} ${GEN})
target_compile_options(fuzz_consumers PRIVATE ${FUZZ_FLAGS})
target_link_libraries(fuzz_consumers PUBLIC Eigen3::Eigen spdlog::spdlog fastcdr fastrtps Ceres::ceres)

set(DDS_FUZZ_TARGETS plan vehicle_state target_estimate link_model backfill_request
                     measurement_batch heartbeat rssi_measurement)
foreach(t IN LISTS DDS_FUZZ_TARGETS)
  fuzz_target(fuzz_${t} SOURCES ${S}/tests/fuzz/targets/fuzz_${t}.cc LIBS fuzz_consumers)
endforeach()

# Incoming RSSI samples at the fusion centre: the real FusionCore (Add -> Classify -> journal ->
# live filter) driven operation by operation.
fuzz_target(fuzz_fusion_sample
  SOURCES ${S}/tests/fuzz/targets/fuzz_fusion_sample.cc
  LIBS fuzz_consumers)

# MCAP reader (meshsense-replay's input), with our writer for the round trip; zstd from Debian.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
fuzz_target(fuzz_mcap
  SOURCES ${S}/tests/fuzz/targets/fuzz_mcap.cc ${S}/common/mcap/reader.cc
          ${S}/common/mcap/writer.cc ${S}/common/io/crc32c.cc
  LIBS PkgConfig::ZSTD)
