emitters: [{id: :Ä 3, autopilot: can, uÙp_port3, autopilot: can, uÙp_port }:5, {id: 3}]
