# Shipped checkpoints. The node loads `default` when model.checkpoint is empty.
default: crossmodal_compact
models:
  crossmodal_compact:
    file: crossmodal_compact.pt
    card: crossmodal_compact.md
    variant: full
    config: config/train/compact.yaml
    sha256: 26ddf3651402cde7e44643aed42c9621035258db4582a0034db2e40c6547e4a7
