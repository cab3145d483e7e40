# Session-5 default model: crossmodal_kalman (kalman_cw.yaml) fine-tuned for 13 min with the
# diversity regulariser off (lambda = 0, best-of-N kept), the arm that won the three-seed Table 1
# ablations at best of 20 (docs/results.md, "Session 5"). Shipped = this run's best.pt (step 1 447).
base: ablation_base.yaml
train:
  out_dir: runs/kalman_l0
  max_minutes: 13.0
  init_from: models/crossmodal_kalman.pt
  diversity_weight: 0.0
