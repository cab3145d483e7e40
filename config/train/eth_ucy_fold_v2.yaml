# ETH/UCY, one trajectory_only model per leave-one-scene-out fold, session 17: the recipe of
# eth_ucy_fold.yaml (model, losses, batch) with a real budget. Session 14's folds ran 100-500
# steps, 0.1-0.6 of an epoch of a fold's ~6 500 training windows; this runs 3 000 steps (about
# 3.7 epochs) with a cosine schedule and picks the best of six checkpoints on the fold's whole
# `val` folder. Rule: docs/results/session17/eth_ucy_rule.md (written before training).
# Per fold: train.train_data=/tmp/eth_ds/<scene>/train train.val_data=/tmp/eth_ds/<scene>/val
base: eth_ucy_fold.yaml
train:
  out_dir: runs/eth_ucy_fold_v2_eth
  max_steps: 3000
  lr_schedule: cosine
  lr_final_fraction: 0.05
  val_every_steps: 500
  val_max_batches: 0            # the whole val folder
  max_minutes: 0.0  # the default, which eth_ucy_fold.yaml sets otherwise
