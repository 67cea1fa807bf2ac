cmake_minimum_required(VERSION 3.25)
project(meshsense VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(MESHSENSE_BIN_DIR ${PROJECT_BINARY_DIR}/bin)
set(MESHSENSE_TEST_BIN_DIR ${PROJECT_BINARY_DIR}/tests)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(Meshsense)
include(GNUInstallDirs)

# Every dependency comes from Debian's archive (see README.md for why each is here).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_program(FASTDDSGEN fastddsgen REQUIRED)

include(GoogleTest)
enable_testing()

add_compile_definitions(MESHSENSE_VERSION="${PROJECT_VERSION}")

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tests)

# cmake --install: binaries (meshsense_executable), the QoS profiles, units and docs.
install(FILES deploy/qos/meshsense.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/meshsense/qos)
install(DIRECTORY deploy/systemd/ DESTINATION lib/systemd/system FILES_MATCHING PATTERN "*.service" PATTERN "*.target")
install(DIRECTORY deploy/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/meshsense/scenarios OPTIONAL)
install(PROGRAMS deploy/security/make-pki DESTINATION ${CMAKE_INSTALL_DATADIR}/meshsense/security)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
