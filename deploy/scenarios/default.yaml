# The default mission (thesis Fig. 6.19): three aircraft leave the ground station to localise two
# 433 MHz emitters that are both beyond direct radio range of the base (link center 461 m). The
# aircraft plan in priority order over the multi-hop mesh, so one of them tends to stay between
# the others and the base as a relay. Keys: docs/scenarios.md; the mission: section, docs/mission.md.
name: default
description: Three aircraft, two emitters beyond direct range of the base, multi-hop mesh.
duration_s: 600
seed: 1
base: {x_m: 0, y_m: 0, z_m: 2}
noise: {sigma_db: 2.9}
receiver: {listen_radius_m: 800}
link: {model: erfc, center_m: 461, width_m: 195, offset: 0.085}
emitters:
  - {id: 1, x_m: 1000, y_m: 600, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
  - {id: 2, x_m: -300, y_m: 1100, kappa: 10.61, alpha: 3.48, beacon_hz: 5}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 45, altitude_m: 100, autopilot: serial, priority: 1}
  - {id: 2, airframe: tempest, x_m: -60, y_m: 40, psi_deg: 0, altitude_m: 110, autopilot: udp, priority: 2}
  - {id: 3, airframe: tempest, x_m: 60, y_m: -40, psi_deg: 90, altitude_m: 120, autopilot: can, priority: 3}
mission:
  comm: multihop
  order: given
planner:
  # Where the team is told to look (a search area, not the truth): a prior per expected emitter
  # until the fusion center's estimate of it arrives.
  search:
    - {emitter_id: 1, x_m: 850, y_m: 500, sigma_m: 300}
    - {emitter_id: 2, x_m: -200, y_m: 950, sigma_m: 300}
