# Ablation: Table 1 row Env -: no external features (no CNN_3D / CNN_2D, no Omega).
# Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
base: compact.yaml
model:
  variant: no_env
train:
  out_dir: runs/no_env
