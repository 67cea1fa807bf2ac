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
# The long soaks keep their output, passed or not: its soak.json is the result (tests/support/work_dir.py).
set_tests_properties(soak.mission_with_faults_2_hours PROPERTIES
  LABELS "soak;long_soak" TIMEOUT 9000 SKIP_RETURN_CODE 77 ENVIRONMENT MESHSENSE_KEEP_TEST_DIRS=1)

# The same soak with every process in a podman container of its own (issue 14, docs/containers.md):
# container kills and network disconnects; a short one in ./deploy/test, 30 minutes with --soak.
# Skipped, saying why, where podman cannot run containers.
add_test(NAME container.soak_3_aircraft
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR} 300 --containers ${PROJECT_BINARY_DIR} --speed 2)
set_tests_properties(container.soak_3_aircraft PROPERTIES
  LABELS "soak;container" TIMEOUT 1200 SKIP_RETURN_CODE 77 RESOURCE_LOCK podman)
add_test(NAME container.soak_30_minutes
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR} 1800 --containers ${PROJECT_BINARY_DIR})
set_tests_properties(container.soak_30_minutes PROPERTIES
  LABELS "soak;container;long_soak" TIMEOUT 3600 SKIP_RETURN_CODE 77 RESOURCE_LOCK podman
  ENVIRONMENT MESHSENSE_KEEP_TEST_DIRS=1)

# The emulated mesh discovering through Discovery Servers, the primary killed and restarted
# (issue 14, docs/deployment.md "Discovery Server"): nothing lost, estimates through the backup.
add_test(NAME soak.discovery_server_loss
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/discovery_server_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR} 150)
set_tests_properties(soak.discovery_server_loss PROPERTIES
  LABELS soak TIMEOUT 900 SKIP_RETURN_CODE 77)

# deploy/containers/compose.yaml with podman-compose, one container per node, with a service
# killed, a container crashed, one stopped and started, one disconnected from the mesh network
# (issue 14, docs/containers.md "One container per node"). Skipped, saying why, where podman or
# podman-compose cannot run.
add_test(NAME container.compose_3_aircraft
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.py ${MESHSENSE_BIN_DIR}
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(container.compose_3_aircraft PROPERTIES
  LABELS "container" TIMEOUT 900 SKIP_RETURN_CODE 77 RESOURCE_LOCK podman)
