# Phase 2 of the two-phase recipe (session 10): the shipped architecture (kalman_l0_scratch.yaml)
# with its bev branch warm-started from phase 1's tracks-only model (tracks_l0_scratch.yaml,
# train.init_tracks_from) and the environment's terms at zero (training/tracks_warm_start.py), so
# it starts where the tracks-only model is and keeps the rasters only as far as they pay. The
# camera branch starts fresh. 80 training minutes or 20 epochs, whichever comes first (session 10:
# 20 epochs in 73.6 min, 30.1 + 73.6 on two cores with torchrun), the warm starts' rate 5e-4
# decayed by a cosine; resumable like phase 1. Measured and not adopted (docs/results.md "Session 10").
base: kalman_l0_scratch.yaml
train:
  out_dir: runs/kalman_l0_from_tracks
  max_minutes: 80.0
  lr: 0.0005
  init_tracks_from: runs/tracks_l0_scratch/best.pt
