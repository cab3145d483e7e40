# Phase 1 of the two-phase recipe (session 10): the tracks-only model trained with the shipped
# recipe (Kalman-CV prior, agent frames, polynomial decoder, mode head, class weights, lambda = 0)
# from scratch, 30 training minutes, the rate decayed by a cosine over that budget. Its bev weights
# warm-start the LiDAR model of kalman_l0_from_tracks.yaml (phase 2), whose environment terms start
# at zero. Resumable: run the same command again and the minutes already spent count.
base: tracks_v3_scratch.yaml
train:
  train_data: datasets/corpus_v2/train
  val_data: datasets/corpus_v2/val
  out_dir: runs/tracks_l0_scratch
