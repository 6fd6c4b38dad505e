# A tiny version of config/reversal.yaml and config/budget.yaml for the workflow tests.
seed: 11
rate_hz: 500
earth: simplified
spin: decoupled
error_rate_hz: 50
timeseries_rate_hz: 10
divergence_bound_m: 1000000.0
chunk:
  run_samples: 300000
imu_models:
  table1: {spec: paper_table1, distribution: normal}
  sf_only: {spec: paper_table1, distribution: normal, terms: [scale_factor]}
  bias: {spec: paper_table1, distribution: normal, terms: [bias]}
  scale_factor: {spec: paper_table1, distribution: normal, terms: [scale_factor]}
  installation: {spec: paper_table1, distribution: normal, terms: [installation]}
  noise: {spec: paper_table1, distribution: normal, terms: [noise]}
report:
  name: test_beyond
  title: "crmsim beyond-the-paper test"
studies:
  reversal:
    trajectories: [stationary]
    duration_s: {stationary: 24}
    imu_models: [sf_only]
    draws: 4
    schemes:
      - {scheme: crm, omega_r1_dps: [30, 60], k: [2]}
      - {scheme: crm_reversing, omega_r1_dps: [30, 60], k: [2], reverse_every: 1, accel_dps2: 600}
  budget:
    trajectories: [stationary]
    duration_s: {stationary: 12}
    imu_models: [table1, bias, scale_factor, installation, noise]
    draws: 60
    budget:
      total: table1
      terms: {bias: bias, scale_factor: scale_factor, installation: installation, noise: noise}
    schemes:
      - {scheme: crm, omega_r1_dps: [60], k: [2, 3]}
