# meshsense-console in a real browser (issue 13): Debian's headless Chromium driven by Selenium
# during a short mission over the emulated mesh. Saves the screenshot docs/img/console.png came
# from (pass a path as a third argument to copy it).
add_test(NAME console.browser_shows_the_mission_live
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/console_browser_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(console.browser_shows_the_mission_live PROPERTIES
  LABELS integration TIMEOUT 180 SKIP_RETURN_CODE 77)

add_test(NAME console.service_config_and_http
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/console_service_test.py ${MESHSENSE_BIN_DIR})
set_tests_properties(console.service_config_and_http PROPERTIES LABELS integration TIMEOUT 120)
