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
model:
  variant: full
  modalities: [bev, frontal]
  bev_static_channels: 0
  frontal_static_channels: 0
  cnn_channels: [8, 16, 32, 64]
  cnn_kernel: 5
  cnn_strides: [3, 3, 2, 2]
  cnn_input_pool: 2
  node_dim: 64
  node_mlp_layers: 2
  gnn_dim: 64
  gnn_mlp_layers: 3
  gnn_rounds: 2
  cond_dim: 64
  latent_dim: 16
  encoder_hidden: [128, 128, 128]
  decoder_hidden: [128, 128, 128]
  bev_scale_m: 10.0
  frontal_scale_px: 20.0
  flow_scale_px: 4.0
  cv_residual: true
  prior: kalman_cv
  prior_fit_steps: 5
  agent_frame: true
  agent_frame_min_speed_mps: 0.5
  decoder_basis: polynomial
  decoder_poly_degree: 4
  mode_scorer: true
train:
  seed: 0
  train_data: datasets/corpus_v2/train
  val_data: datasets/corpus_v2/val
  out_dir: runs/kalman_l0_frozen_tracks
  epochs: 20
  max_steps: 0
  max_minutes: 60.0
  batch_size: 8
  lr: 0.001
  lr_schedule: cosine
  lr_final_fraction: 0.05
  weight_decay: 0.0
  grad_clip: 5.0
  num_workers: 0
  torch_threads: 1
  val_every_steps: 800
  val_max_batches: 60
  log_every_steps: 50
  resume: true
  init_tracks_from: models/crossmodal_tracks_l0.pt
  freeze_tracks: true
  train_samples: 10
  kl_weight: 1.0
  recon_weight: 1.0
  diversity_weight: 0.0
  sigma_g: 0.02
  zero_z_weight: 1.0
  cross_weight: 1.0
  modality_weights: [1.0, 0.2]
  val_samples: 10
  semantic_dropout: 0.5
  mode_candidates: 6
  mode_score_weight: 1.0
  class_loss_weights: [0.70, 0.87, 0.93, 2.64, 1.11, 1.0]
