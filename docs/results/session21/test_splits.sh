#!/bin/bash
# Session 21: the default (crossmodal_tracks_cam_v5, its LiDAR branch) and motion_only's crossmodal_tracks_v5, with
# the top mode moved toward the filter's path, on every synthetic test split, two at a time. The old figures are
# session 20's (docs/results/session20/test_splits.sh: env_v5 = the same LiDAR branch with session 17's handoff).
# Usage: docs/results/session21/test_splits.sh OUT_DIR [CHECKPOINT NAME] (venv on PATH)
set -euo pipefail
OUT=${1:?OUT_DIR}; CK=${2:-models/crossmodal_tracks_cam_v5.pt}; NAME=${3:-cam_v5}; mkdir -p "$OUT"
one() { OMP_NUM_THREADS=1 crossmodal-eval --checkpoint "$CK" --name "$NAME" --data $1 --views bev --threads 1 --samples 1 20 --baselines kalman_cv constant_velocity kalman_ctrv kalman_cv_adaptive --json "$OUT"/$2_$NAME.json > "$OUT"/$2_$NAME.log 2>&1; }
one datasets/corpus_v2/test test_v2 & one datasets/corpus_v3/test test_v3 & wait
one datasets/corpus_v4/test test_v4 & one datasets/corpus_v5/test test_v5 & wait
one datasets/corpus_v2/test_fresh fresh_v2 & one datasets/corpus_v3/test_fresh fresh_v3 & wait
# generated in session 21 after the choice (docs/corpus.md): seeds 9 700 000+
one datasets/corpus_v5/test_fresh fresh_v5
echo done
