# Does the shared cross-modal embedding help the LiDAR-only branch when the camera carries
# information the LiDAR and the tracks lack? (issue 13, "give the embedding a fair chance")
# Corpus v2img (docs/corpus.md): the v2 seeds rendered with inputs.frontal.static_source: image, so
# the frontal view sees the RGB image with the simulator's camera-only cues (turn indicators, brake
# lights) instead of the semantic label map: train = the first 40 of v2's 77 recordings (700 steps x
# batch 8 = 5 600 windows, about one pass), val = the first 2 (only the final validation reads it;
# nothing is chosen on it here), test = v2's 30 test seeds. Same arms, steps and seeds as the
# Table 1 plan's Emb and w/o Emb. crossmodal-ablations --plan config/ablations/embedding_image.yaml
base_config: config/train/ablation_base.yaml
out_dir: runs/ablations_img
test_data: datasets/corpus_v2img/test
steps: 700
seeds: [0, 1, 2]
samples: [1, 20]
common_overrides:
  - train.train_data=datasets/corpus_v2img/train
  - train.val_data=datasets/corpus_v2img/val
  - train.val_every_steps=700
  - train.val_max_batches=40
  - train.torch_threads=1
  - train.num_workers=0
  - train.log_every_steps=100
arms:
  emb: []                                  # shared cross-modal embedding (S-CM)
  wo_emb: [model.variant=single_modal]     # each view its own CVAE, no cross terms
comparisons:
  - [wo_emb, emb]
baselines: [constant_velocity, kalman_cv]
