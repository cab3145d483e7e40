# ETH/UCY leave-one-out fold 'zara1': fitted on /tmp/h2/ethtrain_zara1 = crossmodal-import eth-ucy --scene zara1 --split train --obs 8 --pred 12 --out /tmp/h2/ethtrain_zara1
# (500 of its windows, evenly spread); used by python -m crossmodal_ros.tools.evaluate_eth_ucy for scene 'zara1' only.
# Per-class noise of the Kalman baselines (core/kalman_noise.py), chosen on a training split by
# crossmodal_ros/tools/fit_kalman.py (procedure: docs/evaluation.md). Regenerate, do not hand-edit.
fit:
  procedure: 'per class: grid search of the process/measurement noise ratios minimising
    mean FDE@4s, then the measurement std by maximum likelihood of the innovations
    (closed form); docs/evaluation.md'
  agents:
    all: 6041
    pedestrian: 6041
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
    kalman_cv/all: 0.9612783172097248
    kalman_cv/pedestrian: 0.9612783172097248
    kalman_ctrv/all: 1.2252423282725722
    kalman_ctrv/pedestrian: 1.2252423282725722
  at_grid_edge:
  - kalman_cv/all
  - kalman_cv/pedestrian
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
  data: /tmp/h2/ethtrain_zara1
  windows: 500
  command: python -m crossmodal_ros.tools.fit_kalman --data /tmp/h2/ethtrain_zara1
    --out /tmp/h2/kalman_noise_eth_ucy_zara1.yaml --max-samples 500
kalman_cv:
  car:
    accel_psd_m2ps3: 0.0341242
    meas_std_m: 0.00584159
  truck:
    accel_psd_m2ps3: 0.0341242
    meas_std_m: 0.00584159
  bus:
    accel_psd_m2ps3: 0.0341242
    meas_std_m: 0.00584159
  pedestrian:
    accel_psd_m2ps3: 0.0341242
    meas_std_m: 0.00584159
  cyclist:
    accel_psd_m2ps3: 0.0341242
    meas_std_m: 0.00584159
  unknown:
    accel_psd_m2ps3: 0.0341242
    meas_std_m: 0.00584159
kalman_ctrv:
  car:
    accel_psd_m2ps3: 0.0999791
    meas_std_m: 0.0177809
    yaw_accel_psd_rad2ps3: 0.00316162
  truck:
    accel_psd_m2ps3: 0.0999791
    meas_std_m: 0.0177809
    yaw_accel_psd_rad2ps3: 0.00316162
  bus:
    accel_psd_m2ps3: 0.0999791
    meas_std_m: 0.0177809
    yaw_accel_psd_rad2ps3: 0.00316162
  pedestrian:
    accel_psd_m2ps3: 0.0999791
    meas_std_m: 0.0177809
    yaw_accel_psd_rad2ps3: 0.00316162
  cyclist:
    accel_psd_m2ps3: 0.0999791
    meas_std_m: 0.0177809
    yaw_accel_psd_rad2ps3: 0.00316162
  unknown:
    accel_psd_m2ps3: 0.0999791
    meas_std_m: 0.0177809
    yaw_accel_psd_rad2ps3: 0.00316162
