# Thesis ch. 6.2.1 and 6.2.4: two aircraft localise an emitter 17 m from the fusion center, so
# communication is nearly perfect and both fly close to the emitter. The flights were compared
# over their first 3 minutes: RMS error 34.2 m, final error 26.6 m (real flights), MI 9.0 nats.
# As flown: the Skywalker (14 m/s, 23.2 deg/s) is vehicle 1 and plans first, the Tempest
# (18 m/s, 18 deg/s) plans second; altitude separation 100 / 120 m.
name: two-uav-near
description: Two aircraft, one emitter 17 m from the base (good communication, ch. 6.2.1).
duration_s: 180
seed: 1
base: {x_m: 0, y_m: 0, z_m: 2}
noise: {sigma_db: 2.9}
receiver: {listen_radius_m: 800}
link: {model: erfc, center_m: 461, width_m: 195, offset: 0.085}
emitters:
  - {id: 1, x_m: 12, y_m: 12, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
aircraft:
  - {id: 1, airframe: skywalker-x8, x_m: -300, y_m: -200, psi_deg: 40, altitude_m: 100, autopilot: serial, priority: 1}
  - {id: 2, airframe: tempest, x_m: -350, y_m: -150, psi_deg: 40, altitude_m: 120, autopilot: udp, priority: 2}
mission:
  comm: multihop
  order: given
planner:
  # Where the team is told to look (a search area, not the truth): a prior per expected emitter
  # until the fusion center's estimate of it arrives.
  search:
    - {emitter_id: 1, x_m: 50, y_m: -30, sigma_m: 300}
