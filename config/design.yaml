# A design: which rotation scheme gives the smallest navigation error for this IMU, these flights and these
# motors? `snakemake --cores 2 --configfile config/design.yaml` (or `crmsim design ...`, which writes such a
# file) builds the candidates within the motor limits, screens them with the theory and the closed forms, and
# runs paired Monte Carlo draws in rounds until the best scheme (or the set within delta of it) is selected
# with probability >= 1 - alpha, or the run budget is spent. Outputs: results/design/ranking.parquet,
# candidates.parquet, recommended.txt (crmsim simulate lines), recommended.yaml (a confirmation study), and
# reports/design/design.html + .pdf. Keys and defaults: docs/design.md.
seed: 2022
rate_hz: 1000
design:
  imu: paper_table1            # a built-in spec or your IMU's YAML file (config/imu/*.yaml shows the keys)
  distribution: normal         # every constant drawn per axis as N(0, value^2): a fleet of such units
  trajectories: [stationary, ballistic]
  duration_s: {stationary: 60}
  max_rate_dps: 360            # fastest rate of either platform
  max_accel_dps2: 720          # motor acceleration: reversal ramps
  encoder_bits: 0              # 0: perfect encoders
  measure: ph_final_m          # minimise |final horizontal position error| ...
  objective: worst             # ... of the worse of the two flights, per paired draw (the mean is reported too)
  delta: 2.0                   # m (about 6 % of the 33 m level): closer candidates are as good as each other
  alpha: 0.05
  budget_runs: 60000
  block: 50                    # draws of the first round; round r holds block x growth^r
  growth: 2
  max_draws: 1550
