# The paper's layer sizes (supplementary "Implementation"). Not for a CPU node: the decoder
# alone has billions of parameters. Never instantiated in tests.
# Interpretations: CNN channels before the last set are not given (chosen 64/128/256); the
# GNN message MLP is 256 wide and returns 512 (= node size, see docs/model.md); the
# encoder's last layer (512) is split into mean and log-variance (256 each).
model:
  variant: full
  modalities: [bev, frontal]
  cnn_channels: [64, 128, 256, 512]
  cnn_kernel: 5
  cnn_strides: [3, 3, 2, 2]
  node_dim: 512
  node_mlp_layers: 2
  gnn_dim: 256
  gnn_mlp_layers: 3
  gnn_rounds: 2
  cond_dim: 256
  latent_dim: 256
  encoder_hidden: [1024, 6400, 25600, 6400, 1024]
  decoder_hidden: [1024, 6400, 25600, 102400, 25600, 6400, 1024]
  cv_residual: true
train:
  out_dir: runs/paper
  train_samples: 20
  diversity_weight: 10.0
