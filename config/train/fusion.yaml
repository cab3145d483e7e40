# Ablation: Table 1 'Mul Fus': c_bev and c_frontal fused (needs both views at test time).
# Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
base: compact.yaml
model:
  variant: fusion
train:
  out_dir: runs/fusion
