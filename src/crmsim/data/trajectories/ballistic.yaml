# The paper's Table 6 launch state: 45 kg, 400 m/s, pitch 30 deg, yaw 30 deg, roll 0, spin 45 rad/s,
# 38.1 N 112 E 780 m, 105 kPa. The paper gives no calibre or drag law: a 155 mm reference area and a
# constant drag coefficient give the ~9 m/s^2 initial drag deceleration of the paper's Fig. 9.
# Attitude follows the velocity (zero angle of attack); the roll rate decays linearly.
name: ballistic
kind: ballistic
start: {lat_deg: 38.1, lon_deg: 112.0, h_m: 780, speed_mps: 400, pitch_deg: 30, yaw_deg: 30, roll_deg: 0}
projectile:
  mass_kg: 45
  reference_area_m2: 0.018869
  drag_coefficient: 0.2114
  spin_rad_s: 45
  spin_decay_rad_s2: 0.2
atmosphere: {pressure_pa: 105000, temperature_k: 288.15}
drag: true
max_duration_s: 300
