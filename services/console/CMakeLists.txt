# meshsense-console (issue 13): the ground station's web page. The state model is a library
# (console_core, unit-tested without DDS); the node wires it to the topics and to cpp-httplib.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)

meshsense_library(console_core
  SOURCES console_core.cc console_snapshot.cc
  PUBLIC_DEPS meshsense::msg meshsense::models nlohmann_json::nlohmann_json)

# The page's files, embedded in the binary at build time (nothing is read or fetched at run time).
set(CONSOLE_WEB index.html console.js console.css)
set(CONSOLE_WEB_NAMES /index.html /console.js /console.css)
list(TRANSFORM CONSOLE_WEB PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/ OUTPUT_VARIABLE CONSOLE_WEB_FILES)
set(CONSOLE_ASSETS ${CMAKE_CURRENT_BINARY_DIR}/console_assets.cc)
string(REPLACE ";" "\\;" _files "${CONSOLE_WEB_FILES}")
string(REPLACE ";" "\\;" _names "${CONSOLE_WEB_NAMES}")
add_custom_command(OUTPUT ${CONSOLE_ASSETS}
  COMMAND ${CMAKE_COMMAND} -DOUT=${CONSOLE_ASSETS} "-DFILES=${_files}" "-DNAMES=${_names}"
          "-DTYPES=text/html\;text/javascript\;text/css"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${CONSOLE_WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding the console's web page")

meshsense_executable(meshsense-console
  SOURCES console_main.cc console_node.cc ${CONSOLE_ASSETS}
  DEPS meshsense::console_core meshsense::service PkgConfig::HTTPLIB)
target_include_directories(meshsense-console PRIVATE ${PROJECT_SOURCE_DIR})

meshsense_test(console_test
  SOURCES test/console_core_test.cc
  DEPS meshsense::console_core
  LABELS unit)
