# Session 16: crossmodal_tracks_v4 (tracks_v4_finetune.yaml) fine-tuned on corpus v5 (the v4
# settings with the parked cars in a kerbside parking lane, `crossmodal-dataset generate
# --kerb-parking`, new seeds) together with v4, v3 and v2. Real parked cars stand beside the outer
# lane, the v4 ones beyond the sidewalk (docs/results/session16/selection_rule.md). The session-15
# recipe: 8 000 steps at lr 3e-4, cosine; the run's own choice is last.pt. Resumable.
base: tracks_v23_finetune_control.yaml
train:
  train_data: datasets/corpus_v5/train
  extra_train_data: [datasets/corpus_v4/train, datasets/corpus_v3/train, datasets/corpus_v2/train]
  val_data: datasets/corpus_v5/val
  out_dir: runs/tracks_v5_finetune
  init_from: models/crossmodal_tracks_v4.pt
