# Ablation: Table 1 'w/o Emb': each view's CVAE trained on its own (no cross-modal terms).
# Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
base: compact.yaml
model:
  variant: single_modal
train:
  out_dir: runs/single_modal
