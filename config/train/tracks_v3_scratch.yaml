# Phase 1 on corpus v3 (session 12): the recipe of tracks_l0_scratch.yaml (the tracks-only model,
# Kalman-CV prior, agent frames, polynomial decoder, mode head, class weights, lambda = 0, 30 training
# minutes, cosine rate) on corpus v3, whose tracks carry a per-agent tracker noise 0.05-1x the v2
# tracker's (crossmodal-dataset generate --tracker-noise-scale 0.05 1.0): real tracks range from
# annotation-clean to a LiDAR tracker's. docs/results/session12/selection_rule.md. Resumable.
base: tracks_v23_scratch.yaml
train:
  out_dir: runs/tracks_v3_scratch
  extra_train_data: []  # the default, which tracks_v23_scratch.yaml sets otherwise
