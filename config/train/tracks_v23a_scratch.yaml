# Phase 1 of session 13: tracks_v23_scratch.yaml (corpus v2 + v3) with the Kalman prior's measurement
# noise estimated per agent from its own history (model.prior_kalman_adaptive_floor_m, core/kalman_cv.py
# history_meas_std_m): the fixed per-class 0.15 m smooths a clean track like a noisy one and lags, and
# that prior loses to constant velocity on Argoverse 2 while its adaptive form does not.
# docs/results/session13/selection_rule.md. Resumable.
base: tracks_v23_scratch.yaml
model:
  prior_kalman_adaptive_floor_m: 0.02
train:
  out_dir: runs/tracks_v23a_scratch
