# Thesis ch. 6.1.1: one aircraft near the base localises one emitter inside direct radio range.
name: single-near
description: One aircraft, one emitter 350 m from the base.
duration_s: 300
seed: 1
base: {x_m: 0, y_m: 0, z_m: 2}
noise: {sigma_db: 2.9}
receiver: {listen_radius_m: 800}
link: {model: erfc, center_m: 461, width_m: 195, offset: 0.085}
emitters:
  - {id: 1, x_m: 250, y_m: 250, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 0, altitude_m: 100, autopilot: serial, priority: 1}
mission:
  comm: multihop
planner:
  # Where the team is told to look (a search area, not the truth): a prior per expected emitter
  # until the fusion center's estimate of it arrives.
  search:
    - {emitter_id: 1, x_m: 200, y_m: 150, sigma_m: 300}
