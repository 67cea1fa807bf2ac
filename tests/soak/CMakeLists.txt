# Soak with faults (issue 8): a whole mission in real time with services killed and nodes cut off.
# The 5-minute soak runs in ./deploy/test; the 2-hour one (memory slope, solve time) only with
# ./deploy/test --soak.
add_test(NAME soak.mission_with_faults_5_minutes
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR} 300)
set_tests_properties(soak.mission_with_faults_5_minutes PROPERTIES
  LABELS soak TIMEOUT 1200 SKIP_RETURN_CODE 77)
add_test(NAME soak.mission_with_faults_2_hours
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR} 7200)
set_tests_properties(soak.mission_with_faults_2_hours PROPERTIES
  LABELS "soak;long_soak" TIMEOUT 9000 SKIP_RETURN_CODE 77)
