# Phase 2 of session 15: tracks_env_v23_frozen.yaml unchanged (the tracks-only weights fixed, only
# the environment's terms and the camera branch learn, on corpus v2 + v3, which have the camera
# images) on top of crossmodal_tracks_v4 (tracks_v4_finetune.yaml, adopted by rule 1 of
# docs/results/session15/selection_rule.md). 4 205 steps (train.max_steps, so that evaluations beside
# it cannot shorten it). Resumable.
base: tracks_env_v23_frozen.yaml
train:
  out_dir: runs/tracks_env_v4_frozen
  init_tracks_from: models/crossmodal_tracks_v4.pt
