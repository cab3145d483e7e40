# ETH/UCY pedestrians: the trajectory_only variant (no rasters) on datasets written by
# crossmodal-import eth-ucy (see docs/real-data.md). Short budget on a shared 2-core VM.
model:
  variant: trajectory_only
  modalities: [bev]
  bev_static_channels: 0        # 0 = from the dataset's InputsConfig (3 + len(STATIC_LABELS) with semantics)
  frontal_static_channels: 0    # 0 = len(STATIC_LABELS) for label maps, 3 for RGB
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
  bev_scale_m: 0.5             # pedestrians: residuals on CV are < 1 m (10 m left short runs jagged, 2 m still noisy at step 1)
  frontal_scale_px: 20.0
  flow_scale_px: 4.0
  cv_residual: true            # decoder predicts the residual on a constant-velocity prior
train:
  seed: 0
  train_data: /tmp/eth_ds/all_8_12/train
  val_data: /tmp/eth_ds/all_8_12/val
  out_dir: runs/eth_ucy_8_12
  epochs: 1000
  max_steps: 0
  max_minutes: 8.0
  batch_size: 8
  lr: 0.001
  weight_decay: 0.0
  grad_clip: 5.0
  num_workers: 0                # overlap shard decoding with compute
  torch_threads: 1
  val_every_steps: 200
  val_max_batches: 25
  log_every_steps: 50
  resume: true
  train_samples: 10
  kl_weight: 1.0
  recon_weight: 1.0
  diversity_weight: 1.0         # 10 spread the 20 samples ~0.9 m already at the first step (ADE >> CV)
  sigma_g: 0.1
  zero_z_weight: 0.0            # as the ETH/UCY runs of docs/real-data.md were trained
  cross_weight: 1.0
  modality_weights: [1.0, 1.0]
  val_samples: 20
