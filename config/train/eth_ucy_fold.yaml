# ETH/UCY, one trajectory_only model per leave-one-scene-out fold (issue 13): trained on the
# fold's `train` folder only, selected on its `val` folder (docs/real-data.md, models/eth_ucy_8_12.md).
# Model and losses = eth_ucy.yaml. The issue-13 options (prior: least_squares, agent_frame: true,
# decoder_basis: polynomial, with and without zero_z_weight 1) were tried on the eth fold and lost
# on its whole val folder (card: "Option comparison"); only the budget differs from eth_ucy.yaml.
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
  out_dir: runs/eth_ucy_fold_eth
  epochs: 1000
  max_steps: 200                # a step budget (a 6-minute one gave 34 steps on the loaded 2 cores); eth got 500, see the card
  max_minutes: 25.0             # safety cap only
  batch_size: 8
  lr: 0.001
  weight_decay: 0.0
  grad_clip: 5.0
  num_workers: 0
  torch_threads: 1
  val_every_steps: 100
  val_max_batches: 25           # the first 200 val windows (unshuffled: mostly one file); the flat curve makes best ~ last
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
