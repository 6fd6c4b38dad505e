# Level and at rest, heading North (roll axis North, so C_b^n = I); the paper's stationary case.
# The duration is usually set by the user (--duration); 60 s by default.
name: stationary
start: {lat_deg: 38.1, lon_deg: 112.0, h_m: 780, speed_mps: 0, yaw_deg: 0, pitch_deg: 0, roll_deg: 0}
segments:
  - {duration_s: 60, label: at rest}
