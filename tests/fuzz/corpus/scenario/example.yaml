# Example scenario: every key of the format (docs/scenarios.md), three aircraft on the three
# autopilot transports, a 433 MHz and a WiFi emitter. Values are the thesis's defaults unless noted.
name: example
description: Three aircraft (MAVLink serial, MAVLink UDP, CAN), two emitters beyond direct range.
duration_s: 600          # sim seconds
seed: 1                  # RSSI noise and beacon phases
origin:                  # the local frame's origin (x North, y East, z Up); gateways use the same
  lat_deg: 40.13
  lon_deg: -105.24
  alt_m: 1700
base: {x_m: 0, y_m: 0, z_m: 2}      # ground-station antenna
noise: {sigma_db: 2.9}              # Gaussian RSSI noise
receiver: {listen_radius_m: 800}    # 3-D range within which a receiver hears a beacon
link:                               # truth of the mesh's packet erasure channel (docs/models.md)
  model: erfc                       # erfc | disc | perfect
  center_m: 461
  width_m: 195
  offset: 0.085
physics: {dt_s: 0.01, telemetry_hz: 20, truth_hz: 10}
autopilot:                          # the emulated autopilots
  offboard_timeout_s: 1.0           # PX4 COM_OF_LOSS_T
  loiter_radius_m: 0                # when a command names none; 0 = 1.5 v0 / omega_max
  roll_time_constant_s: 0           # 0 = the thesis's unicycle (turn rate follows at once)
  climb_rate_mps: 2.0
emitters:
  - {id: 1, x_m: 700, y_m: 500, kappa: 11.5, alpha: 3.5, beacon_hz: 5}
  - {id: 2, x_m: -400, y_m: 900, kappa: 10.61, alpha: 3.48, beacon_hz: 5,
     wifi_mac: "02:00:00:00:00:02"}
aircraft:
  - {id: 1, airframe: tempest, x_m: 0, y_m: 0, psi_deg: 45, altitude_m: 100,
     autopilot: serial, priority: 1}
  - {id: 2, airframe: skywalker-x8, x_m: -100, y_m: 50, psi_deg: 0, altitude_m: 120,
     autopilot: udp, udp_port: 0, priority: 2}
  - {id: 3, airframe: tempest, x_m: 100, y_m: -50, psi_deg: 90, altitude_m: 100,
     autopilot: can, priority: 3, initial_mode: cruise}
