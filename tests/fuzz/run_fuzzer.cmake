# cmake -DFUZZER=bin -DSEEDS=dir -DWORK=dir -DSECONDS=n -DRUNS=n [-DWRITE_SEEDS=ON] -P run_fuzzer.cmake
# One bounded libFuzzer run: every seed (valid, invalid and regression inputs) first, then new
# inputs mutated from them until SECONDS or RUNS. New inputs go to WORK/corpus (fresh each run, the
# committed seeds stay untouched); a crash, leak, UB report or timeout leaves its input in
# WORK/artifacts and fails the test.
foreach(v FUZZER SEEDS WORK SECONDS RUNS)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_fuzzer.cmake: -D${v}= missing")
  endif()
endforeach()
if(NOT EXISTS ${FUZZER})
  message(FATAL_ERROR "fuzzer ${FUZZER} was not built (cmake --build builds it)")
endif()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/corpus ${WORK}/artifacts)
set(seed_dirs)
if(EXISTS ${SEEDS})
  list(APPEND seed_dirs ${SEEDS})
endif()
# WRITE_SEEDS: the target writes its own seeds (serialized DDS samples, always matching the IDL)
# when MESHSENSE_FUZZ_WRITE_SEEDS names a directory.
if(WRITE_SEEDS)
  file(MAKE_DIRECTORY ${WORK}/seeds)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env MESHSENSE_FUZZ_WRITE_SEEDS=${WORK}/seeds ${FUZZER}
                  RESULT_VARIABLE seed_rc)
  file(GLOB written ${WORK}/seeds/*)
  if(NOT seed_rc EQUAL 0 OR NOT written)
    message(FATAL_ERROR "${FUZZER} did not write its seeds (exit ${seed_rc})")
  endif()
  list(APPEND seed_dirs ${WORK}/seeds)
endif()
execute_process(
  COMMAND ${FUZZER} -max_total_time=${SECONDS} -runs=${RUNS} -timeout=10 -rss_limit_mb=2048
          -max_len=8192 -print_final_stats=1 -artifact_prefix=${WORK}/artifacts/
          ${WORK}/corpus ${seed_dirs}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(GLOB found ${WORK}/artifacts/*)
  message(FATAL_ERROR "${FUZZER} failed (exit ${rc}): ${found}\n"
                      "reproduce with: ${FUZZER} <that file>; once fixed, keep the file in ${SEEDS}")
endif()
