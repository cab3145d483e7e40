# Shipped checkpoints. The node loads `default` when model.checkpoint is empty.
default: crossmodal_compact
models:
  crossmodal_compact:
    file: crossmodal_compact.pt
    card: crossmodal_compact.md
    variant: no_reg
    config: config/train/compact.yaml
    sha256: c1dfc1824de19d92ff61a2ebd2a96323440df10ad04cc4fd922c8f39288ffa94
