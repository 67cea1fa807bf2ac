# Thesis Fig. 6.21: four aircraft and one emitter far from the base; the multi-hop utility makes
# the lower-priority aircraft form a relay chain back to the ground station.
name: four-uav-chain
description: Four aircraft, one emitter 1700 m from the base, multi-hop relay chain.
duration_s: 600
seed: 1
base: {x_m: 0, y_m: 0, z_m: 2}
noise: {sigma_db: 2.9}
receiver: {listen_radius_m: 800}
link: {model: erfc, center_m: 461, width_m: 195, offset: 0.085}
emitters:
  - {id: 1, x_m: 1500, y_m: 800, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 60, altitude_m: 100, autopilot: serial, priority: 1}
  - {id: 2, airframe: tempest, x_m: -50, y_m: 30, psi_deg: 60, altitude_m: 110, autopilot: serial, priority: 2}
  - {id: 3, airframe: tempest, x_m: 50, y_m: -30, psi_deg: 60, altitude_m: 120, autopilot: udp, priority: 3}
  - {id: 4, airframe: tempest, x_m: 0, y_m: 60, psi_deg: 60, altitude_m: 130, autopilot: can, priority: 4}
mission:
  comm: multihop
  order: given
planner:
  # Where the team is told to look (a search area, not the truth): a prior per expected emitter
  # until the fusion center's estimate of it arrives.
  search:
    - {emitter_id: 1, x_m: 1300, y_m: 700, sigma_m: 300}
