# crmsim default study: the paper's K-value question asked properly.
# Every key is validated (crmsim/data/config.schema.yaml and crmsim.preflight) before any job runs.
# Units: deg/s for rotation rates, s, Hz, m; IMU error magnitudes live in the IMU spec files.

# Study seed. Every IMU draw (constants and noise) derives from SeedSequence(seed, spawn_key=(draw, ...)):
# draw d is the same IMU realisation for every scheme, K, rate and trajectory (paired comparisons).
seed: 2022

# IMU sample rate (Hz). 1 kHz keeps the algorithmic error of an ideal IMU below 1 mm (see docs/testing.md).
rate_hz: 1000

# Earth model, the same in truth and navigation: full (WGS-84, Earth and transport rate) or
# simplified (the paper's: none of them, g = 9.80665 m/s^2).
earth: full

# decoupled: platform A cancels the projectile's roll (the IMU turns at omega_r1 in the non-spinning frame);
# strapped: the IMU also sees the 45 rad/s spin.
spin: decoupled

# Rate (Hz) at which errors are evaluated for the statistics (final, signed max-abs, rms) and the
# divergence check.
error_rate_hz: 100

# Rate (Hz) of the stored error time series (for the runs a study selects under `timeseries`).
timeseries_rate_hz: 10

# A run whose 3-D position error exceeds this (m), or goes non-finite, stops with status "diverged".
divergence_bound_m: 1000000.0

# Work per simulate job, in run-samples (runs x IMU samples). At ~25 ns per run-sample (one thread,
# benchmarks/bench_batch.py, truth included) this is ~25 s of compute per job locally; raise it for a cluster
# (minutes per job).
chunk:
  run_samples: 1000000000

# IMU error models: a built-in spec name (config/imu/*.yaml) or a YAML path, and how its values are used:
# fixed (the values themselves) or normal (each constant drawn per axis as N(0, value^2)).
imu_models:
  # The paper's idealisation: Table 1 biases and white noise only.
  bias_only: {spec: bias_only, distribution: normal}
  # All of Table 1: biases, scale factors, installation errors, noise.
  table1: {spec: paper_table1, distribution: normal}
  # Which error model did the paper's Table 7 simulate? Table 1's terms alone and together, drawn (normal)
  # and at the listed values themselves (fixed), for the `table7` study.
  bias: {spec: paper_table1, distribution: normal, terms: [bias]}
  bias_noise: {spec: paper_table1, distribution: normal, terms: [bias, noise]}
  scale_factor: {spec: paper_table1, distribution: normal, terms: [scale_factor]}
  installation: {spec: paper_table1, distribution: normal, terms: [installation]}
  table1_constants: {spec: paper_table1, distribution: normal, terms: [bias, scale_factor, installation]}
  bias_fixed: {spec: paper_table1, distribution: fixed, terms: [bias]}
  bias_noise_fixed: {spec: paper_table1, distribution: fixed, terms: [bias, noise]}
  table1_constants_fixed: {spec: paper_table1, distribution: fixed, terms: [bias, scale_factor, installation]}
  table1_fixed: {spec: paper_table1, distribution: fixed}

# The report's title and output folder (reports/ for this file; reports/<name>/ for other config files).
report:
  name: default
  title: "Does the K-value optimum hold? crmsim default study"

# Each study lists trajectories, schemes, IMU models and draws. Optional per study:
#   arms: [constants, noise]   constant errors and noise apart, on the same draws: for each IMU model M of the
#                              study (a model without `terms`) also run M_constants (M's bias, scale factor and
#                              installation errors, no white noise or bias instability) and M_noise (M's noise
#                              alone). The runs carry base_imu_model and arm (total | constants | noise).
#                              Names M_constants / M_noise must not be taken by another model.
#   sequential: {block: B, max_draws: N, growth: G, futility: F, measures: [...]}
#                              draws in rounds (round r holds B G^r draws; G = 1 by default), each round only for
#                              the groups whose verdict is still undecided, up to N; after any round, a
#                              group whose power calculation asks for more than F N draws (F = 2) stops. Every
#                              test is then at alpha / (number of rounds). See docs/statistics.md.

# How verdicts are decided (docs/statistics.md §5): error rate, procedure (screen | kn) and the indifference
# margin per measure, relative to the best mean and/or absolute. These are the defaults.
verdicts:
  alpha: 0.05
  procedure: screen
  margins:
    default: {relative: 0.05}

studies:
  # K sweep at omega_r1 = 60 deg/s (0 is SRM; K = omega_r2 / omega_r1), plus a SINS baseline, on the paper's own
  # two settings. Each IMU model also runs as its constant errors alone and its noise alone (arms), on the same
  # draws. Draws come in rounds that double (200, then 400, 800, 1600: looks at 200, 600, 1400 and 3000 draws),
  # each round only for the groups whose answer is still open (crmsim.sequential): the biases-only constants
  # settle in the first round, Table 1's totals take more, and a group whose power calculation asks for more
  # than twice the budget stops with that number stated.
  # (The manoeuvre trajectories yaw_manoeuvre and accel_decel, and omega_r1 = 30, fit here as well; each costs
  # minutes more: a 120 s or 365 s run is 2-6 stationary runs.)
  k_sweep:
    description: "K sweep at omega_r1 = 60 deg/s, stationary and ballistic, two IMU models and their arms"
    trajectories: [stationary, ballistic]
    # run length per trajectory (s); the others use their own (ballistic: until it is back at launch height)
    duration_s: {stationary: 60}
    imu_models: [bias_only, table1]
    arms: [constants, noise]
    sequential: {block: 200, growth: 2, max_draws: 3000}
    schemes:
      - {scheme: sins}
      - {scheme: crm, omega_r1_dps: [60], k: [-4, -3, -2, -1, "-1/2", 0, "1/4", "1/3", "1/2", 1, 2, 3, 4]}
  # The paper's Table 5: K = 2 at eight platform-A rates, stationary (the rate claim), with the constants arm
  # and the same rounds.
  same_k:
    description: "K = 2 with omega_r1 from 5 to 100 deg/s (paper Table 5), stationary"
    trajectories: [stationary]
    duration_s: {stationary: 60}
    imu_models: [bias_only, table1]
    arms: [constants]
    sequential: {block: 200, growth: 2, max_draws: 3000}
    schemes:
      - {scheme: crm, omega_r1_dps: [5, 10, 20, 30, 40, 50, 60, 100], k: [2]}
  # The paper's Table 2 rate pairs as printed (omega_r1 varies with K) and the Table 7 ballistic
  # comparison SINS / SRM / CRM 60/120, with error time series for the envelope figure.
  paper_schemes:
    description: "Paper Table 2 rate pairs and the Table 7 SINS/SRM/CRM ballistic comparison"
    trajectories: [stationary, ballistic]
    duration_s: {stationary: 60}
    imu_models: [table1]
    # fixed size (its K claims group the printed pairs, whose omega_r1 varies with K): the draws a power
    # calculation on 50 draws asked for to decide the ballistic group (about 1,100)
    draws: 1000
    schemes:
      - {scheme: sins}
      - {scheme: srm, omega_r1_dps: [60]}
      - {scheme: crm, pairs_dps: [[180, 45], [180, 60], [120, 60], [120, 120], [120, 0], [60, 120], [60, 180], [45, 180]]}
    timeseries: {draws: 20, trajectories: [ballistic]}
  # The paper's Table 7 (SRM 60 and CRM 60/120 on the ballistic flight) for every error model above: the report
  # puts the paper's values beside each model's and names the closest (docs/findings.md).
  table7:
    description: "Table 7 schemes on the ballistic flight for each IMU error model"
    trajectories: [ballistic]
    imu_models: [bias_fixed, bias_noise_fixed, table1_constants_fixed, table1_fixed, bias, bias_noise, scale_factor,
                 installation, table1_constants, table1]
    draws: 6
    schemes:
      - {scheme: srm, omega_r1_dps: [60]}
      - {scheme: crm, pairs_dps: [[60, 120]]}
