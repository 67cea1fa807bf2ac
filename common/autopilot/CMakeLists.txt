# autopilot: the gateway's AutopilotLink (MAVLink 2, meshsense CAN) and the transports of both
# ends (serial, UDP, SocketCAN, Unix seqpacket, pseudo-terminals). I/O only at this layer; the
# codecs are in common/protocol.
meshsense_library(autopilot
  SOURCES channel.cc can_channel.cc mavlink_link.cc can_link.cc
  PUBLIC_DEPS meshsense::protocol meshsense::io meshsense::util)

meshsense_test(can_frames_transport_test
  SOURCES test/can_frames_transport_test.cc
  DEPS meshsense::autopilot
  LABELS unit)
meshsense_test(mavlink_link_test
  SOURCES test/mavlink_link_test.cc
  DEPS meshsense::autopilot
  LABELS unit)
