# Ablation: Table 2/3 'S-CM_10 w/o reg': no regulariser, i.e. a plain CVAE: lambda = 0 and one
# posterior sample per target (no best-of-N). Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
model:
  variant: no_reg
  modalities: [bev, frontal]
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
  bev_scale_m: 10.0
  frontal_scale_px: 20.0
  flow_scale_px: 4.0
  cv_residual: true            # decoder predicts the residual on a constant-velocity prior
train:
  seed: 0
  train_data: datasets/synth/train
  val_data: datasets/synth/val
  out_dir: runs/no_reg
  epochs: 20
  max_steps: 0
  max_minutes: 55.0
  batch_size: 8
  lr: 0.001
  weight_decay: 0.0
  grad_clip: 5.0
  num_workers: 1                # overlap shard decoding with compute
  torch_threads: 0              # 0 = torch default; 1 on a busy shared machine
  val_every_steps: 500
  val_max_batches: 0
  log_every_steps: 50
  resume: true
  train_samples: 10
  kl_weight: 1.0
  recon_weight: 1.0
  diversity_weight: 10.0
  sigma_g: 0.02                 # 0.2 m top-down (bev_scale_m = 10), 0.4 px frontal
  zero_z_weight: 1.0            # z = 0 (the N = 1 prediction) reconstructs the future too (not in the paper)
  cross_weight: 1.0
  modality_weights: [1.0, 1.0]
  val_samples: 10
