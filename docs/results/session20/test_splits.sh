#!/bin/bash
# Session 20: the LiDAR default (crossmodal_tracks_env_v5, the bev branch of crossmodal_tracks_cam_v5) on every
# synthetic test split, two at a time. Usage: docs/results/session20/test_splits.sh OUT_DIR (venv on PATH)
set -euo pipefail
OUT=${1:?OUT_DIR}; mkdir -p "$OUT"
one() { OMP_NUM_THREADS=1 crossmodal-eval --checkpoint models/crossmodal_tracks_env_v5.pt --name env_v5 --data $1 --views bev --threads 1 --samples 1 20 --baselines kalman_cv constant_velocity kalman_ctrv kalman_cv_adaptive --json "$OUT"/$2_env_v5.json > "$OUT"/$2_env_v5.log 2>&1; }
one datasets/corpus_v2/test test_v2 & one datasets/corpus_v3/test test_v3 & wait
one datasets/corpus_v4/test test_v4 & one datasets/corpus_v5/test test_v5 & wait
one datasets/corpus_v2/test_fresh fresh_v2 & one datasets/corpus_v3/test_fresh fresh_v3 & wait
echo done
