# Ablation: past tracks only (no rasters), top-down metres: motion_only branch, pedestrian datasets.
# Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
base: compact.yaml
model:
  variant: trajectory_only
  modalities: [bev]
train:
  out_dir: runs/trajectory_only
  sigma_g: 0.1
  zero_z_weight: 0.0            # the trajectory-only runs so far were trained without it
