#!/usr/bin/env bash
# Session 20's camera-image experiment (docs/results/session20/camera_image_rule.md), from the
# corpora of docs/corpus.md (v5img, v5lab) to the comparisons. Usage: camera_image.sh OUT (venv on PATH)
set -euo pipefail
OUT=${1:?OUT_DIR}; mkdir -p "$OUT"
export OMP_NUM_THREADS=1
crossmodal-train --config config/train/tracks_cam_img.yaml                                   # arm I
crossmodal-train --config config/train/tracks_cam_lab.yaml                                   # arm L
crossmodal-train --config config/train/tracks_cam_img.yaml train.out_dir=runs/tracks_cam_img_step0 \
    train.max_steps=1 train.lr=0.0 train.val_every_steps=0                                   # arm T: step 0
E="--views frontal_m --threads 2 --samples 1 20 --baselines kalman_cv constant_velocity kalman_ctrv"
crossmodal-eval --checkpoint runs/tracks_cam_img/best.pt --name cam_I --data datasets/corpus_v5img/test $E --json "$OUT/I.json"
crossmodal-eval --checkpoint runs/tracks_cam_lab/best.pt --name cam_L --data datasets/corpus_v5lab/test $E --json "$OUT/L.json"
crossmodal-eval --checkpoint runs/tracks_cam_img_step0/last.pt --name cam_T --data datasets/corpus_v5img/test $E --json "$OUT/T.json"
for pair in "I T" "I L" "L T"; do
  set -- $pair
  for B in top N=1; do
    crossmodal-compare "$OUT/$1.json" "$OUT/$2.json" --view frontal_m --method-a cam_$1 --method-b cam_$2 \
        --block-a $B --block-b $B --by class --markdown "$OUT/test_$1_vs_$2_$B.md"
  done
done
# the label-map arm against the tracks model on v5lab's validation split (T rebuilt for label maps:
# a checkpoint carries its preprocessing)
crossmodal-train --config config/train/tracks_cam_lab.yaml train.out_dir=runs/tracks_cam_lab_step0 \
    train.max_steps=1 train.lr=0.0 train.val_every_steps=0
crossmodal-eval --checkpoint runs/tracks_cam_lab/best.pt --name cam_L --data datasets/corpus_v5lab/val $E --json "$OUT/L_val.json"
crossmodal-eval --checkpoint runs/tracks_cam_lab_step0/last.pt --name cam_T --data datasets/corpus_v5lab/val $E --json "$OUT/T_val.json"
for B in top N=1; do
  crossmodal-compare "$OUT/L_val.json" "$OUT/T_val.json" --view frontal_m --method-a cam_L --method-b cam_T \
      --block-a $B --block-b $B --by class --markdown "$OUT/val_L_vs_T_$B.md"
done
