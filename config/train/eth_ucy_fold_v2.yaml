# ETH/UCY, one trajectory_only model per leave-one-scene-out fold, session 17: the recipe of
# eth_ucy_fold.yaml (model, losses, batch) with a real budget. Session 14's folds ran 100-500
# steps, 0.1-0.6 of an epoch of a fold's ~6 500 training windows; this runs 3 000 steps (about
# 3.7 epochs) with a cosine schedule and picks the best of six checkpoints on the fold's whole
# `val` folder. Rule: docs/results/session17/eth_ucy_rule.md (written before training).
# Per fold: train.train_data=/tmp/eth_ds/<scene>/train train.val_data=/tmp/eth_ds/<scene>/val
model:
  variant: trajectory_only
  modalities: [bev]
  bev_static_channels: 0
  frontal_static_channels: 0
  cnn_channels: [8, 16, 32, 64]
  cnn_kernel: 5
  cnn_strides: [3, 3, 2, 2]
  node_dim: 64
  node_mlp_layers: 2
  gnn_dim: 64
  gnn_mlp_layers: 3
  gnn_rounds: 2
  cond_dim: 64
  latent_dim: 16
  encoder_hidden: [128, 128, 128]
  decoder_hidden: [128, 128, 128]
  bev_scale_m: 0.5
  frontal_scale_px: 20.0
  flow_scale_px: 4.0
  cv_residual: true
train:
  seed: 0
  train_data: /tmp/eth_ds/eth/train
  val_data: /tmp/eth_ds/eth/val
  out_dir: runs/eth_ucy_fold_v2_eth
  epochs: 1000
  max_steps: 3000
  lr_schedule: cosine
  lr_final_fraction: 0.05
  batch_size: 8
  lr: 0.001
  weight_decay: 0.0
  grad_clip: 5.0
  num_workers: 0
  torch_threads: 1
  val_every_steps: 500
  val_max_batches: 0            # the whole val folder
  log_every_steps: 50
  resume: true
  train_samples: 10
  kl_weight: 1.0
  recon_weight: 1.0
  diversity_weight: 1.0
  sigma_g: 0.1
  zero_z_weight: 0.0
  cross_weight: 1.0
  modality_weights: [1.0, 1.0]
  val_samples: 20
