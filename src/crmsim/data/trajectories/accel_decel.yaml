# The paper's Table 4 sequence: 6 x 20 s at +-10 m/s^2 along the roll axis (heading North).
name: accel_decel
start: {lat_deg: 38.1, lon_deg: 112.0, h_m: 780, speed_mps: 0, yaw_deg: 0, pitch_deg: 0, roll_deg: 0}
segments:
  - {duration_s: 20, accel_mps2: 10, label: accelerate}
  - {duration_s: 20, accel_mps2: -10, label: decelerate}
  - {duration_s: 20, accel_mps2: 10, label: accelerate}
  - {duration_s: 20, accel_mps2: -10, label: decelerate}
  - {duration_s: 20, accel_mps2: 10, label: accelerate}
  - {duration_s: 20, accel_mps2: -10, label: decelerate}
