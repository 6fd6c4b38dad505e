# Beyond the paper: error budget per IMU term (and platform/encoder) for CRM at K = -2, 2, 3, 4.
# Each term runs alone on the same draws (IMU models restricted with `terms`), and the all-terms runs are
# decomposed by regression on the drawn error values; crmsim.budget compares the two.
# Run: snakemake --cores 2 --configfile config/budget.yaml   (report in reports/budget/)
seed: 2024
rate_hz: 1000
earth: full
spin: decoupled
error_rate_hz: 100
timeseries_rate_hz: 10
divergence_bound_m: 1000000.0
chunk:
  run_samples: 1000000000
imu_models:
  table1: {spec: paper_table1, distribution: normal}
  bias: {spec: paper_table1, distribution: normal, terms: [bias]}
  scale_factor: {spec: paper_table1, distribution: normal, terms: [scale_factor]}
  installation: {spec: paper_table1, distribution: normal, terms: [installation]}
  noise: {spec: paper_table1, distribution: normal, terms: [noise]}
  ideal: {spec: ideal}
report:
  name: budget
  title: "Error budget of compound rotation modulation per error term"
studies:
  budget:
    description: "One-term-at-a-time and regression error budgets, stationary and ballistic"
    trajectories: [stationary, ballistic]
    duration_s: {stationary: 60}
    imu_models: [table1, bias, scale_factor, installation, noise, ideal]
    draws: 100
    budget:
      total: table1
      terms: {bias: bias, scale_factor: scale_factor, installation: installation, noise: noise}
      platform: ideal
    schemes:
      # perfect platform: the IMU terms one at a time
      - {scheme: crm, omega_r1_dps: [60], k: [-2, 2, 3, 4]}
      # 16-bit encoders with 20" noise and a 0.1 deg/s motor ripple at 5 Hz: the platform/encoder term
      - scheme: crm
        omega_r1_dps: [60]
        k: [-2, 2, 3, 4]
        motor: {A: {ripple_dps: 0.1, ripple_hz: 5}, B: {ripple_dps: 0.1, ripple_hz: 5}}
        encoder: {A: {bits: 16, noise_arcsec: 20}, B: {bits: 16, noise_arcsec: 20}}
