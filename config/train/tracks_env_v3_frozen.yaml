# Phase 2 on corpus v3 (session 12): kalman_l0_frozen_tracks.yaml (the tracks-only weights fixed,
# only the environment's terms and the camera branch learn) on corpus v3 (per-agent tracker noise
# 0.05-1x, docs/corpus.md), on top of the phase-1 model of tracks_v3_scratch.yaml
# (models/crossmodal_tracks_v3.pt), for 30 training minutes: session 11's phase-2 validation score
# was flat from its first evaluation on. docs/results/session12/selection_rule.md. Resumable.
base: tracks_env_v23_frozen.yaml
train:
  out_dir: runs/tracks_env_v3_frozen
  max_steps: 0
  max_minutes: 30.0
  init_tracks_from: models/crossmodal_tracks_v3.pt
  extra_train_data: []  # the default, which tracks_env_v23_frozen.yaml sets otherwise
