# Tracks-only candidate, class-weighted: kalman_tracks.yaml fine-tuned from its run's best checkpoint
# (runs/kalman_tracks/best.pt, step 5 000) with every loss term weighted per class by the train
# split's Kalman-CV FDE@4s of "all" over that of the class (config/kalman_noise.yaml fit:
# 4.68 m / car 6.69, truck 5.35, bus 5.01, pedestrian 1.77, cyclist 4.21; unknown 1).
base: kalman_tracks.yaml
train:
  out_dir: runs/kalman_tracks_cw
  max_minutes: 45.0
  init_from: runs/kalman_tracks/best.pt
  class_loss_weights: [0.70, 0.87, 0.93, 2.64, 1.11, 1.0]
