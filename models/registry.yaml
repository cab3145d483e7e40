# Shipped checkpoints. The node loads `default` when model.checkpoint is empty.
default: crossmodal_compact
models:
  crossmodal_compact:
    file: crossmodal_compact.pt
    card: crossmodal_compact.md
    variant: full
    config: config/train/compact.yaml
    sha256: 2f5f50710548719cb3eaf424c91bf5f15c37654f16492e7ea7935e99acc703fc
