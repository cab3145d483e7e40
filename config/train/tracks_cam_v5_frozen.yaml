# Session 20: the camera branch in metres (`frontal_m`, docs/model.md 44). The tracks-only model
# crossmodal_tracks_v5's weights, fixed, in a branch whose environment terms read the camera's
# rasters (frontal labels and flow) at each agent's pixel position; only those terms learn
# (train.freeze_tracks), so at step 0 it predicts exactly what the tracks-only model predicts.
# Corpus v2 + v3 (the corpora with camera images), the phase-2 recipe's 4 205 steps, picked on v3
# val. Resumable.
base: tracks_env_v23_frozen.yaml
model:
  modalities: [frontal_m]
train:
  out_dir: runs/tracks_cam_v5_frozen
  init_tracks_from: models/crossmodal_tracks_v5.pt
  modality_weights: [1.0]
