# A tiny study for the workflow tests: seconds, not minutes. Same shape as config/config.yaml.
seed: 7
rate_hz: 500
earth: full
spin: decoupled
error_rate_hz: 50
timeseries_rate_hz: 10
divergence_bound_m: 1000000.0
chunk:
  run_samples: 30000
imu_models:
  bias_only: {spec: bias_only, distribution: normal}
  table1: {spec: paper_table1, distribution: normal}
report:
  name: test
  title: "crmsim workflow test"
studies:
  k_sweep:
    trajectories: [stationary, ballistic]
    duration_s: {stationary: 6, ballistic: 4}
    imu_models: [bias_only, table1]
    draws: 4
    schemes:
      - {scheme: sins}
      - {scheme: crm, omega_r1_dps: [60], k: [-2, 0, "1/2", 1, 2, 3]}
  same_k:
    trajectories: [stationary]
    duration_s: {stationary: 6}
    imu_models: [bias_only]
    draws: 4
    schemes:
      - {scheme: crm, omega_r1_dps: [10, 20, 60], k: [2]}
  paper_schemes:
    trajectories: [ballistic]
    duration_s: {ballistic: 4}
    imu_models: [table1]
    draws: 3
    schemes:
      - {scheme: sins}
      - {scheme: srm, omega_r1_dps: [60]}
      - {scheme: crm, pairs_dps: [[60, 120]]}
    timeseries: {draws: 3}
