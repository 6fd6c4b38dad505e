# The paper's Table 3 angular-motion sequence (12 segments, 365 s). "Left" is positive yaw
# (counter-clockwise seen from above). Speed: 0 -> 100 m/s -> 0.
name: yaw_manoeuvre
start: {lat_deg: 38.1, lon_deg: 112.0, h_m: 780, speed_mps: 0, yaw_deg: 0, pitch_deg: 0, roll_deg: 0}
segments:
  - {duration_s: 10, accel_mps2: 10, label: accelerate}
  - {duration_s: 45, yaw_rate_dps: 2, label: turn left 2 deg/s}
  - {duration_s: 10, label: uniform}
  - {duration_s: 45, yaw_rate_dps: -3, label: turn right 3 deg/s}
  - {duration_s: 45, label: uniform}
  - {duration_s: 45, yaw_rate_dps: -2, label: turn right 2 deg/s}
  - {duration_s: 45, label: uniform}
  - {duration_s: 45, yaw_rate_dps: -3, label: turn right 3 deg/s}
  - {duration_s: 10, label: uniform}
  - {duration_s: 45, yaw_rate_dps: 3, label: turn left 3 deg/s}
  - {duration_s: 10, label: uniform}
  - {duration_s: 10, accel_mps2: -10, label: decelerate}
