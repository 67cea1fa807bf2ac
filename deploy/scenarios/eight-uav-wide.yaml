# Issue 14 (scale): eight aircraft and six emitters on a ring 1.0-1.1 km from the base, beyond its
# direct range (link centre 461 m): the team has to spread out, relay and localise all six. Run live
# at real time: meshsense-mission run deploy/scenarios/eight-uav-wide.yaml --speed 1 --out DIR
name: eight-uav-wide
description: Eight aircraft, six emitters on a ring beyond direct range of the base, multi-hop mesh.
duration_s: 600
seed: 1
base: {x_m: 0, y_m: 0, z_m: 2}
noise: {sigma_db: 2.9}
receiver: {listen_radius_m: 800}
link: {model: erfc, center_m: 461, width_m: 195, offset: 0.085}
emitters:
  - {id: 1, x_m: 1000, y_m: 400, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
  - {id: 2, x_m: 300, y_m: 1050, kappa: 10.61, alpha: 3.48, beacon_hz: 5}
  - {id: 3, x_m: -700, y_m: 800, kappa: 11.0, alpha: 3.5, beacon_hz: 5}
  - {id: 4, x_m: -1050, y_m: -200, kappa: 11.5, alpha: 3.4, beacon_hz: 5}
  - {id: 5, x_m: -300, y_m: -1000, kappa: 10.8, alpha: 3.5, beacon_hz: 5}
  - {id: 6, x_m: 750, y_m: -800, kappa: 11.2, alpha: 3.45, beacon_hz: 5}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 20, altitude_m: 100, autopilot: serial, priority: 1}
  - {id: 2, airframe: tempest, x_m: -60, y_m: 40, psi_deg: 65, altitude_m: 110, autopilot: udp, priority: 2}
  - {id: 3, airframe: tempest, x_m: 60, y_m: -40, psi_deg: 110, altitude_m: 120, autopilot: can, priority: 3}
  - {id: 4, airframe: tempest, x_m: -40, y_m: -60, psi_deg: 155, altitude_m: 130, autopilot: serial, priority: 4}
  - {id: 5, airframe: tempest, x_m: 40, y_m: 60, psi_deg: 200, altitude_m: 140, autopilot: udp, priority: 5}
  - {id: 6, airframe: tempest, x_m: -80, y_m: -20, psi_deg: 245, altitude_m: 150, autopilot: can, priority: 6}
  - {id: 7, airframe: tempest, x_m: 80, y_m: 20, psi_deg: 290, altitude_m: 160, autopilot: serial, priority: 7}
  - {id: 8, airframe: tempest, x_m: 20, y_m: -80, psi_deg: 335, altitude_m: 170, autopilot: udp, priority: 8}
mission:
  comm: multihop
  order: given
planner:
  search:
    - {emitter_id: 1, x_m: 870, y_m: 330, sigma_m: 300}
    - {emitter_id: 2, x_m: 250, y_m: 900, sigma_m: 300}
    - {emitter_id: 3, x_m: -600, y_m: 700, sigma_m: 300}
    - {emitter_id: 4, x_m: -900, y_m: -150, sigma_m: 300}
    - {emitter_id: 5, x_m: -250, y_m: -870, sigma_m: 300}
    - {emitter_id: 6, x_m: 650, y_m: -700, sigma_m: 300}
