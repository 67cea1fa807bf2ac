# libFuzzer targets (docs/fuzzing.md), label `fuzz`. libFuzzer needs clang, the main build uses GCC:
# the fuzzers are a small CMake project of their own (clang/CMakeLists.txt), built with clang++ by
# an ExternalProject that is part of `all` (so ./deploy/test builds them like everything else) into
# ${CMAKE_BINARY_DIR}/fuzz. Each target then runs in CTest for a bounded time over a fresh copy of
# its seed corpus (corpus/<target>/, which also holds the regression inputs of the crashes found).
# Without clang + libFuzzer the build goes on and one skipped test says why.
option(MESHSENSE_FUZZ "build the libFuzzer targets (needs clang and libclang-rt)" ON)
set(MESHSENSE_FUZZ_SECONDS 15 CACHE STRING "time bound of each fuzz test [s]")
set(MESHSENSE_FUZZ_RUNS 300000 CACHE STRING "bound on the executions of each fuzz test")

set(fuzz_targets receiver_line mavlink can_frame config scenario fusion_sample mcap)
# One target per DDS topic type a service reads (deserialised with the generated type support,
# then validation and the consumers' handling): a few seconds each, with seeds they write
# themselves.
set(dds_fuzz_targets plan vehicle_state target_estimate link_model backfill_request
                     measurement_batch heartbeat rssi_measurement)
set(MESHSENSE_FUZZ_DDS_SECONDS 3 CACHE STRING "time bound of each DDS-sample fuzz test [s]")

# Is there a clang++ that links -fsanitize=fuzzer,address,undefined? (Debian: clang, libclang-rt-14-dev.)
set(fuzz_skip "")
if(NOT MESHSENSE_FUZZ)
  set(fuzz_skip "MESHSENSE_FUZZ=OFF")
else()
  find_program(MESHSENSE_FUZZ_CXX NAMES clang++ clang++-14 clang++-15 clang++-16)
  if(NOT MESHSENSE_FUZZ_CXX)
    set(fuzz_skip "no clang++ (apt-get install clang libclang-rt-14-dev)")
  else()
    set(probe_dir ${CMAKE_CURRENT_BINARY_DIR}/probe)
    file(WRITE ${probe_dir}/probe.cc
         "#include <cstddef>\n#include <cstdint>\n"
         "extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
    execute_process(
      COMMAND ${MESHSENSE_FUZZ_CXX} -fsanitize=fuzzer,address,undefined ${probe_dir}/probe.cc
              -o ${probe_dir}/probe
      RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_VARIABLE probe_err)
    if(NOT probe_rc EQUAL 0)
      string(REGEX REPLACE "\n.*" "" probe_err "${probe_err}")
      if(NOT probe_err)
        set(probe_err "exit ${probe_rc}")
      endif()
      set(fuzz_skip "${MESHSENSE_FUZZ_CXX} cannot link -fsanitize=fuzzer (${probe_err}; apt-get install libclang-rt-14-dev)")
    endif()
  endif()
endif()

if(fuzz_skip)
  message(STATUS "fuzz tests skipped: ${fuzz_skip}")
  add_test(NAME fuzz.unavailable
           COMMAND ${CMAKE_COMMAND} -E echo "fuzz tests skipped: ${fuzz_skip}")
  # Reported as skipped (not passed): the command prints the reason, ctest matches it.
  set_tests_properties(fuzz.unavailable PROPERTIES LABELS fuzz SKIP_REGULAR_EXPRESSION "skipped")
  return()
endif()
message(STATUS "fuzz tests: ${MESHSENSE_FUZZ_CXX}, ${MESHSENSE_FUZZ_SECONDS} s or ${MESHSENSE_FUZZ_RUNS} runs each")

include(ExternalProject)
set(fuzz_bin ${CMAKE_BINARY_DIR}/fuzz/bin)
set(fuzz_byproducts)
foreach(t IN LISTS fuzz_targets dds_fuzz_targets)
  list(APPEND fuzz_byproducts ${fuzz_bin}/fuzz_${t})
endforeach()
cmake_host_system_information(RESULT fuzz_jobs QUERY NUMBER_OF_LOGICAL_CORES)
ExternalProject_Add(meshsense_fuzz
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/clang
  BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
  CMAKE_GENERATOR ${CMAKE_GENERATOR}
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${MESHSENSE_FUZZ_CXX}
             -DMESHSENSE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
             # fastddsgen's output of idl/CMakeLists.txt, for the fusion target's msg types
             -DMESHSENSE_GEN_DIR=${PROJECT_BINARY_DIR}/idl/gen
  BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> -j ${fuzz_jobs}
  # The sub-build tracks the repository's sources itself; running it every time is a no-op
  # when nothing changed.
  BUILD_ALWAYS ON
  BUILD_BYPRODUCTS ${fuzz_byproducts}
  INSTALL_COMMAND ""
  DEPENDS meshsense_msg)

foreach(t IN LISTS fuzz_targets)
  add_test(NAME fuzz.${t}
           COMMAND ${CMAKE_COMMAND} -DFUZZER=${fuzz_bin}/fuzz_${t}
                   -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work/${t}
                   -DSECONDS=${MESHSENSE_FUZZ_SECONDS} -DRUNS=${MESHSENSE_FUZZ_RUNS}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  # RUN_SERIAL: a fuzzer keeps a core busy for its whole time bound; the timing-sensitive
  # integration tests must not share the machine with it.
  set_tests_properties(fuzz.${t} PROPERTIES
    LABELS fuzz RUN_SERIAL ON TIMEOUT 600)
endforeach()
foreach(t IN LISTS dds_fuzz_targets)
  add_test(NAME fuzz.${t}
           COMMAND ${CMAKE_COMMAND} -DFUZZER=${fuzz_bin}/fuzz_${t}
                   -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work/${t} -DWRITE_SEEDS=ON
                   -DSECONDS=${MESHSENSE_FUZZ_DDS_SECONDS} -DRUNS=${MESHSENSE_FUZZ_RUNS}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  set_tests_properties(fuzz.${t} PROPERTIES LABELS fuzz RUN_SERIAL ON TIMEOUT 300)
endforeach()
