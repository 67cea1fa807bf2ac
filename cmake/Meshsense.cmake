# Small helpers so every target is declared the same way: explicit sources, PUBLIC/PRIVATE
# dependencies, a meshsense:: alias, warnings on, binaries in build/bin.

# -Wno-restrict: GCC 12 reports false positives inside libstdc++ string concatenation (GCC bug 105329).
set(MESHSENSE_WARNINGS -Wall -Wextra -Wno-restrict)

# meshsense_library(NAME SOURCES a.cc b.cc PUBLIC_DEPS x PRIVATE_DEPS y)
# Creates static library meshsense_NAME with alias meshsense::NAME. Headers are included as
# "common/<component>/<file>.h" relative to the source root.
function(meshsense_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(meshsense_${name} STATIC ${ARG_SOURCES})
  add_library(meshsense::${name} ALIAS meshsense_${name})
  target_include_directories(meshsense_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(meshsense_${name} PRIVATE ${MESHSENSE_WARNINGS})
  target_link_libraries(meshsense_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# meshsense_executable(NAME SOURCES ... DEPS ... [TEST_TOOL]): binary NAME in build/bin, installed
# by `cmake --install` unless it is a TEST_TOOL.
function(meshsense_executable name)
  cmake_parse_arguments(ARG "TEST_TOOL" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${MESHSENSE_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${MESHSENSE_BIN_DIR})
  if(NOT ARG_TEST_TOOL)
    install(TARGETS ${name} RUNTIME DESTINATION bin)
  endif()
endfunction()

# meshsense_test(NAME SOURCES ... DEPS ... LABELS unit [TIMEOUT s]): a GoogleTest binary whose
# cases are discovered into CTest with the given labels. Every one links test_temp
# (tests/support/temp_dir.h: temporary directories removed once its tests passed).
function(meshsense_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${MESHSENSE_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} meshsense_test_temp GTest::gtest GTest::gmock
                                        GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${MESHSENSE_TEST_BIN_DIR})
  gtest_discover_tests(${name}
    TEST_PREFIX "${name}."
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "MESHSENSE_BIN_DIR=${MESHSENSE_BIN_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()
