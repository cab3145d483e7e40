# Session-4 default-model candidate: smooth.yaml with the constant-velocity Kalman filter (per-class
# noise fitted on the train split, config/kalman_noise.yaml) as the top-down kinematic prior, warm-
# started from models/crossmodal_smooth.pt, the frontal view's loss weight at 0.2 from the start
# (smooth.yaml's run switched to it at step 3 244). docs/model.md, "Session 4".
base: ablation_base.yaml
train:
  out_dir: runs/kalman
  max_minutes: 80.0
  init_from: models/crossmodal_smooth.pt
  class_loss_weights: []  # the default, which ablation_base.yaml sets otherwise
