# ETH/UCY, one trajectory_only model per leave-one-scene-out fold (issue 13): trained on the
# fold's `train` folder only, selected on its `val` folder (docs/real-data.md, models/eth_ucy_8_12.md).
# = eth_ucy.yaml + least-squares prior, agent-centric frames, polynomial decoder and the z = 0
# term (chosen on the eth fold's val among three 5-minute runs; see the model card).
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
  prior: least_squares          # a line through the last 5 observations (smooths annotation jitter)
  prior_fit_steps: 5
  agent_frame: true             # each target in its own heading: world-frame data, rotation invariance for free
  decoder_basis: polynomial     # smooth by construction
  decoder_poly_degree: 4
train:
  seed: 0
  train_data: /tmp/eth_ds/eth/train
  val_data: /tmp/eth_ds/eth/val
  out_dir: runs/eth_ucy_fold_eth
  epochs: 1000
  max_steps: 400               # a step budget: on the shared 2 cores a time budget gave 34 steps under load
  max_minutes: 20.0            # safety cap only
  batch_size: 8
  lr: 0.001
  weight_decay: 0.0
  grad_clip: 5.0
  num_workers: 0
  torch_threads: 1
  val_every_steps: 100
  val_max_batches: 25
  log_every_steps: 50
  resume: true
  train_samples: 10
  kl_weight: 1.0
  recon_weight: 1.0
  diversity_weight: 1.0
  sigma_g: 0.1
  zero_z_weight: 1.0            # z = 0 reconstruction: N = 1 is the conditional mean, not a random sample
  cross_weight: 1.0
  modality_weights: [1.0, 1.0]
  val_samples: 20
