# Default-model candidate, class-weighted: kalman.yaml fine-tuned from its run's weights at step
# 2 000 (runs/kalman/last.pt) with every loss term weighted per class as kalman_tracks_cw.yaml
# (train split's Kalman-CV FDE@4s of "all" over the class's).
base: ablation_base.yaml
train:
  out_dir: runs/kalman_cw
  max_minutes: 55.0
  init_from: runs/kalman_warm_last.pt
