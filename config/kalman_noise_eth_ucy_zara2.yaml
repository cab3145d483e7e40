# ETH/UCY leave-one-out fold 'zara2': fitted on /tmp/h2/ethtrain_zara2 = crossmodal-import eth-ucy --scene zara2 --split train --obs 8 --pred 12 --out /tmp/h2/ethtrain_zara2
# (500 of its windows, evenly spread); used by python -m crossmodal_ros.tools.evaluate_eth_ucy for scene 'zara2' only.
# Per-class noise of the Kalman baselines (core/kalman_noise.py), chosen on a training split by
# crossmodal_ros/tools/fit_kalman.py (procedure: docs/evaluation.md). Regenerate, do not hand-edit.
fit:
  procedure: 'per class: grid search of the process/measurement noise ratios minimising
    mean FDE@4s, then the measurement std by maximum likelihood of the innovations
    (closed form); docs/evaluation.md'
  agents:
    all: 5993
    pedestrian: 5993
  grid:
    kalman_cv_q_over_r2:
    - 9.999999999999999e-06
    - 1.778279410038923e-05
    - 3.1622776601683795e-05
    - 5.623413251903491e-05
    - 0.0001
    - 0.00017782794100389227
    - 0.00031622776601683794
    - 0.0005623413251903491
    - 0.001
    - 0.0017782794100389228
    - 0.0031622776601683794
    - 0.005623413251903491
    - 0.01
    - 0.01778279410038923
    - 0.03162277660168379
    - 0.056234132519034905
    - 0.1
    - 0.1778279410038923
    - 0.31622776601683794
    - 0.5623413251903491
    - 1.0
    - 1.7782794100389228
    - 3.1622776601683795
    - 5.62341325190349
    - 10.0
    - 17.78279410038923
    - 31.622776601683793
    - 56.23413251903491
    - 100.0
    - 177.82794100389228
    - 316.2277660168379
    - 562.341325190349
    - 1000.0
    kalman_ctrv_qa_over_r2:
    - 9.999999999999999e-06
    - 3.1622776601683795e-05
    - 0.0001
    - 0.00031622776601683794
    - 0.001
    - 0.0031622776601683794
    - 0.01
    - 0.03162277660168379
    - 0.1
    - 0.31622776601683794
    - 1.0
    - 3.1622776601683795
    - 10.0
    - 31.622776601683793
    - 100.0
    - 316.2277660168379
    - 1000.0
    kalman_ctrv_qw_over_r2:
    - 9.999999999999999e-06
    - 3.1622776601683795e-05
    - 0.0001
    - 0.00031622776601683794
    - 0.001
    - 0.0031622776601683794
    - 0.01
    - 0.03162277660168379
    - 0.1
    - 0.31622776601683794
    - 1.0
    - 3.1622776601683795
    - 10.0
    - 31.622776601683793
    - 100.0
  objective_fde4_m:
    kalman_cv/all: 1.0249682551121786
    kalman_cv/pedestrian: 1.0249682551121786
    kalman_ctrv/all: 1.309332175000905
    kalman_ctrv/pedestrian: 1.309332175000905
  at_grid_edge: []
  pooled_for:
  - kalman_ctrv/bus
  - kalman_ctrv/car
  - kalman_ctrv/cyclist
  - kalman_ctrv/truck
  - kalman_ctrv/unknown
  - kalman_cv/bus
  - kalman_cv/car
  - kalman_cv/cyclist
  - kalman_cv/truck
  - kalman_cv/unknown
  data: /tmp/h2/ethtrain_zara2
  windows: 500
  command: python -m crossmodal_ros.tools.fit_kalman --data /tmp/h2/ethtrain_zara2
    --out /tmp/h2/kalman_noise_eth_ucy_zara2.yaml --max-samples 500
kalman_cv:
  car:
    accel_psd_m2ps3: 0.0315209
    meas_std_m: 0.00748686
  truck:
    accel_psd_m2ps3: 0.0315209
    meas_std_m: 0.00748686
  bus:
    accel_psd_m2ps3: 0.0315209
    meas_std_m: 0.00748686
  pedestrian:
    accel_psd_m2ps3: 0.0315209
    meas_std_m: 0.00748686
  cyclist:
    accel_psd_m2ps3: 0.0315209
    meas_std_m: 0.00748686
  unknown:
    accel_psd_m2ps3: 0.0315209
    meas_std_m: 0.00748686
kalman_ctrv:
  car:
    accel_psd_m2ps3: 0.0947906
    meas_std_m: 0.0173134
    yaw_accel_psd_rad2ps3: 0.00947906
  truck:
    accel_psd_m2ps3: 0.0947906
    meas_std_m: 0.0173134
    yaw_accel_psd_rad2ps3: 0.00947906
  bus:
    accel_psd_m2ps3: 0.0947906
    meas_std_m: 0.0173134
    yaw_accel_psd_rad2ps3: 0.00947906
  pedestrian:
    accel_psd_m2ps3: 0.0947906
    meas_std_m: 0.0173134
    yaw_accel_psd_rad2ps3: 0.00947906
  cyclist:
    accel_psd_m2ps3: 0.0947906
    meas_std_m: 0.0173134
    yaw_accel_psd_rad2ps3: 0.00947906
  unknown:
    accel_psd_m2ps3: 0.0947906
    meas_std_m: 0.0173134
    yaw_accel_psd_rad2ps3: 0.00947906
