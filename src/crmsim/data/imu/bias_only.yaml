# The paper's idealisation: Table 1 biases and white noise only (no scale factor, no installation error).
name: bias_only
distribution: fixed
gyro:  {bias_dph: [24, 24, 24], arw_dpsh: 0.28}
accel: {bias_mg: [2, 2, 2], vrw_ug_rthz: 50}
