# Ablation: Table 2/3 'S-CM_10 w/o reg': no regulariser, i.e. a plain CVAE: lambda = 0 and one
# posterior sample per target (no best-of-N). Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
base: compact.yaml
model:
  variant: no_reg
train:
  out_dir: runs/no_reg
