emitters: [{id: 1}, {id: 1}]
aircraft: [{id: 3, autopilot: can, udp_port: 5}, {id: 3}]
