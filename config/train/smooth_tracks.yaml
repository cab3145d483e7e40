# Tracks-only model for the node's motion_only branch (model.motion_only): smooth.yaml's
# trajectory options without rasters or the camera view (variant trajectory_only).
base: smooth.yaml
model:
  variant: trajectory_only
  modalities: [bev]
train:
  out_dir: runs/smooth_tracks
  semantic_dropout: 0.0
