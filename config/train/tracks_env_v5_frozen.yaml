# Phase 2 of session 16: the session-15 recipe (tracks_env_v4_frozen.yaml) unchanged (the
# tracks-only weights fixed, only the environment's terms and the camera branch learn, on corpus
# v2 + v3, which have the camera images) on top of crossmodal_tracks_v5 (tracks_v5_finetune.yaml,
# if adopted by rule 1 of docs/results/session16/selection_rule.md). 4 205 steps. Resumable.
base: tracks_env_v23_frozen.yaml
train:
  out_dir: runs/tracks_env_v5_frozen
  init_tracks_from: models/crossmodal_tracks_v5.pt
