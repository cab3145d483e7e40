# ETH/UCY, one trajectory_only model per leave-one-scene-out fold (issue 13): trained on the
# fold's `train` folder only, selected on its `val` folder (docs/real-data.md, models/eth_ucy_8_12.md).
# Model and losses = eth_ucy.yaml. The issue-13 options (prior: least_squares, agent_frame: true,
# decoder_basis: polynomial, with and without zero_z_weight 1) were tried on the eth fold and lost
# on its whole val folder (card: "Option comparison"); only the budget differs from eth_ucy.yaml.
# Per fold: train.train_data=/tmp/eth_ds/<scene>/train train.val_data=/tmp/eth_ds/<scene>/val
base: eth_ucy.yaml
train:
  train_data: /tmp/eth_ds/eth/train
  val_data: /tmp/eth_ds/eth/val
  out_dir: runs/eth_ucy_fold_eth
  max_steps: 200                # a step budget (a 6-minute one gave 34 steps on the loaded 2 cores); eth got 500, see the card
  max_minutes: 25.0             # safety cap only
  val_every_steps: 100
