# Thesis ch. 6.2: two aircraft, one emitter 1250 m from the base, far beyond direct radio range.
# Planned with the multi-hop link model (routes through the other aircraft count), and the
# emulated mesh relays over the best route, so a relay can emerge (ch. 6.2.3).
# Its twin, two-uav-far-direct.yaml, differs only in mission.comm.
name: two-uav-far-multihop
description: Two aircraft, one emitter 1250 m from the base, planned with the multihop link model.
duration_s: 600
seed: 1
base: {x_m: 0, y_m: 0, z_m: 2}
noise: {sigma_db: 2.9}
receiver: {listen_radius_m: 800}
link: {model: erfc, center_m: 461, width_m: 195, offset: 0.085}
emitters:
  - {id: 1, x_m: 1000, y_m: 750, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 50, altitude_m: 100, autopilot: serial, priority: 1}
  - {id: 2, airframe: tempest, x_m: -50, y_m: 30, psi_deg: 50, altitude_m: 120, autopilot: udp, priority: 2}
mission:
  comm: multihop
  order: given
planner:
  # Where the team is told to look (a search area, not the truth): a prior per expected emitter
  # until the fusion center's estimate of it arrives.
  search:
    - {emitter_id: 1, x_m: 850, y_m: 600, sigma_m: 300}
