# Ablation: Table 1 row Soc -: no other agents (the graph of a target is the target alone).
# Everything else as compact.yaml; see crossmodal_ros/networks/variants.py.
base: compact.yaml
model:
  variant: no_soc
train:
  out_dir: runs/no_soc
