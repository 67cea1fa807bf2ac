# Starting and supervising child processes as systemd would (Restart=on-failure with backoff, the
# NOTIFY_SOCKET a child reports READY on):
# used by meshsense-mission (every process of a mission) and meshsense-node (the services of one
# node in one container).
meshsense_library(process
  SOURCES spawn.cc supervisor.cc notify_listener.cc
  PUBLIC_DEPS spdlog::spdlog)

meshsense_test(process_test
  SOURCES test/supervisor_test.cc test/spawn_test.cc test/notify_listener_test.cc
  DEPS meshsense::process)
