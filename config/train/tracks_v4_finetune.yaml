# Session 15: crossmodal_tracks_v23 (tracks_v23_scratch.yaml) fine-tuned on corpus v4 (the v3 noise
# range plus tracked parked cars, `crossmodal-dataset generate --parked-agents`) together with v2 and
# v3. In corpora v2 and v3 every tracked vehicle moves at some point, so a stationary neighbour means
# a queue at a junction; on Argoverse 2 about half the vehicles are parked
# (docs/results/session15/selection_rule.md). 8 000 steps at a third of the rate, cosine; the run's
# own choice is last.pt. Resumable.
base: tracks_v23_finetune_control.yaml
train:
  train_data: datasets/corpus_v4/train
  extra_train_data: [datasets/corpus_v3/train, datasets/corpus_v2/train]
  val_data: datasets/corpus_v4/val
  out_dir: runs/tracks_v4_finetune
