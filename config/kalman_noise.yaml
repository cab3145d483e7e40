# Per-class noise of the Kalman baselines (core/kalman_noise.py), chosen on a training split by
# crossmodal_ros/tools/fit_kalman.py (procedure: docs/evaluation.md). Regenerate, do not hand-edit.
fit:
  procedure: 'per class: grid search of the process/measurement noise ratios minimising
    mean FDE@4s, then the measurement std by maximum likelihood of the innovations
    (closed form); docs/evaluation.md'
  agents:
    all: 21479
    car: 9916
    truck: 1149
    bus: 1489
    pedestrian: 7784
    cyclist: 1141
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
    kalman_cv/all: 4.680167994973347
    kalman_cv/car: 6.691087593660169
    kalman_cv/truck: 5.3539960175005925
    kalman_cv/bus: 5.009834143940419
    kalman_cv/pedestrian: 1.7702384900585368
    kalman_cv/cyclist: 4.206706093785449
    kalman_ctrv/all: 5.640616539258721
    kalman_ctrv/car: 7.364316739578294
    kalman_ctrv/truck: 5.741662946801631
    kalman_ctrv/bus: 5.99770860528369
    kalman_ctrv/pedestrian: 3.2606413928006113
    kalman_ctrv/cyclist: 5.535798677809422
  at_grid_edge:
  - kalman_ctrv/all
  - kalman_ctrv/car
  - kalman_ctrv/truck
  - kalman_ctrv/bus
  - kalman_ctrv/cyclist
  pooled_for:
  - kalman_ctrv/unknown
  - kalman_cv/unknown
  data: datasets/corpus_v2/train
  windows: 3000
  command: python -m crossmodal_ros.tools.fit_kalman --data datasets/corpus_v2/train
    --out config/kalman_noise.yaml --max-samples 3000
kalman_cv:
  car:
    accel_psd_m2ps3: 0.745633
    meas_std_m: 0.153555
  truck:
    accel_psd_m2ps3: 0.636452
    meas_std_m: 0.141867
  bus:
    accel_psd_m2ps3: 0.391814
    meas_std_m: 0.148436
  pedestrian:
    accel_psd_m2ps3: 0.0253479
    meas_std_m: 0.15921
  cyclist:
    accel_psd_m2ps3: 0.227544
    meas_std_m: 0.150845
  unknown:
    accel_psd_m2ps3: 0.265244
    meas_std_m: 0.162863
kalman_ctrv:
  car:
    accel_psd_m2ps3: 6.24143
    meas_std_m: 0.140489
    yaw_accel_psd_rad2ps3: 1.97371e-07
  truck:
    accel_psd_m2ps3: 5.3168
    meas_std_m: 0.129666
    yaw_accel_psd_rad2ps3: 1.68132e-07
  bus:
    accel_psd_m2ps3: 5.62597
    meas_std_m: 0.133382
    yaw_accel_psd_rad2ps3: 1.77909e-07
  pedestrian:
    accel_psd_m2ps3: 0.359297
    meas_std_m: 0.189551
    yaw_accel_psd_rad2ps3: 0.359297
  cyclist:
    accel_psd_m2ps3: 2.10297
    meas_std_m: 0.145016
    yaw_accel_psd_rad2ps3: 2.10297e-07
  unknown:
    accel_psd_m2ps3: 6.35628
    meas_std_m: 0.141776
    yaw_accel_psd_rad2ps3: 2.01003e-07
