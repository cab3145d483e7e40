# The paper's Table 1 structure on corpus v2 (crossmodal-ablations --plan config/ablations/table1.yaml).
# Every arm trains from scratch from config/train/ablation_base.yaml with the same steps and seeds;
# only the listed overrides differ. Scored on the test split (never used for a choice: nothing here
# is tuned, the arms are fixed in advance). docs/results.md, "Session 5: Table 1".
base_config: config/train/ablation_base.yaml
out_dir: runs/ablations
test_data: datasets/corpus_v2/test
steps: 700
seeds: [0, 1, 2]
samples: [1, 20]
common_overrides:
  - train.val_every_steps=700      # one validation, at the end (best.pt = the last weights)
  - train.val_max_batches=40
  - train.torch_threads=1
  - train.num_workers=0
  - train.log_every_steps=100
arms:
  emb: []                                            # shared cross-modal embedding (the paper's S-CM)
  wo_emb: [model.variant=single_modal]               # w/o Emb: each view its own CVAE, no cross terms
  fus: [model.variant=fusion]                        # Mul Fus: both views fused (both needed at test time)
  no_env: [model.variant=no_env]                     # Env-, with the cross-modal terms
  no_soc: [model.variant=no_soc]                     # Soc-, with the cross-modal terms
  no_env_wo_emb: [model.variant=no_env_single_modal] # Env- as the paper's row: no multi-modal learning
  no_soc_wo_emb: [model.variant=no_soc_single_modal] # Soc- as the paper's row
  lambda0: [train.diversity_weight=0.0]              # w/o reg, literal: lambda = 0, best-of-N kept
  cvae: [model.variant=no_reg]                       # w/o reg, plain CVAE: one posterior sample, no lambda
# (A, B): A - B is reported with a recording-level bootstrap interval over the seed-averaged errors.
comparisons:
  - [wo_emb, emb]
  - [fus, emb]
  - [no_env, emb]
  - [no_soc, emb]
  - [no_env_wo_emb, wo_emb]
  - [no_soc_wo_emb, wo_emb]
  - [lambda0, emb]
  - [cvae, emb]
baselines: [constant_velocity, kalman_cv]
