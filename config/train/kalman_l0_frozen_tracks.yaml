# Phase 2 with the tracks-only weights fixed (session 11): the shipped architecture
# (kalman_l0_scratch.yaml) with its bev branch warm-started from the shipped tracks-only model
# (models/crossmodal_tracks_l0.pt, phase 1 = tracks_l0_scratch.yaml, 30.1 min) and those weights
# kept fixed (train.freeze_tracks, training/tracks_warm_start.py): only the environment's terms
# (the CNNs behind F and Omega) and the camera branch learn, so the rasters can add to the
# tracks-only solution but not move it (session 10's phase 2, kalman_l0_from_tracks.yaml, trained
# them and drifted off it). 60 training minutes or 20 epochs, whichever comes first, so that both
# phases stay within 120 minutes on two cores; the scratch recipe's rate 1e-3 (the environment
# terms and the camera branch start fresh) decayed by a cosine; resumable like phase 1.
# Session 11: 5 636 steps in 60.6 min on two cores under torchrun; its last.pt is the bev branch of
# the shipped default crossmodal_tracks_env (models/crossmodal_tracks_env.md).
base: kalman_l0_scratch.yaml
train:
  out_dir: runs/kalman_l0_frozen_tracks
  max_minutes: 60.0
  init_tracks_from: models/crossmodal_tracks_l0.pt
  freeze_tracks: true
