#!/usr/bin/env bash
# Session 19: the rgb branch's own agents against the tracks-only model and Kalman CV, per agent,
# with a recording-level bootstrap (docs/results.md "Session 19"). Validation recordings
# 9 200 001-6; test recordings 9 300 001-4 and 9 100 001-4 (session 18's, which chose nothing).
# Usage: docs/results/session19/rgb_replays.sh OUT_DIR   (11 min on this 2-core machine)
set -euo pipefail
OUT=${1:?OUT_DIR}
mkdir -p "$OUT"
M=crossmodal_tracks_env_v5
VAL="9200001 9200002 9200003 9200004 9200005 9200006"
TEST="9300001 9300002 9300003 9300004 9100001 9100002 9100003 9100004"
for S in $VAL $TEST; do
  [ -d "$OUT/rec$S" ] || crossmodal-sim --seed "$S" --duration-s 30 --out "$OUT/rec$S"
  # the default: LiDAR muted, so the rgb branch serves every cycle after start-up
  [ -f "$OUT/rgb_$S.json" ] || crossmodal-predict-bag "$OUT/rec$S/bag" --out "$OUT/rgb_$S" \
      --mute /sensing/lidar/points --json "$OUT/rgb_$S.json"
  # the camera muted too: the motion_only branch (the tracks-only model) on the same cycles
  [ -f "$OUT/mo_$S.json" ] || crossmodal-predict-bag "$OUT/rec$S/bag" --out "$OUT/mo_$S" \
      --mute /sensing/lidar/points --mute /sensing/camera/front/image_raw --json "$OUT/mo_$S.json"
done
for SPLIT in val test; do
  SEEDS=$VAL; [ $SPLIT = test ] && SEEDS=$TEST
  A=$(for S in $SEEDS; do printf '%s,' "$OUT/rgb_$S.json"; done)
  B=$(for S in $SEEDS; do printf '%s,' "$OUT/mo_$S.json"; done)
  # the agents the camera branch served itself (view rgb_own) against the tracks model on the same rows
  for BLK in N=1 K=6; do
    crossmodal-compare "$A" "$B" --view rgb_own --view-b motion_only --method-a $M --method-b $M \
        --block-a $BLK --block-b $BLK --by class --markdown "$OUT/${SPLIT}_own_tracks_$BLK.md"
  done
  crossmodal-compare "$A" "$A" --view rgb_own --method-a $M --method-b kalman_cv --by class \
      --markdown "$OUT/${SPLIT}_own_kalman_cv.md"
  # every agent of the rgb cycles: the default (rgb) against branch.rgb:=false (motion_only)
  crossmodal-compare "$A" "$B" --view rgb --view-b motion_only --method-a $M --method-b $M --by class \
      --markdown "$OUT/${SPLIT}_rgb_tracks_N=1.md"
  crossmodal-compare "$A" "$B" --view rgb --view-b motion_only --method-a $M --method-b $M \
      --metric brier_minFDE --by class --markdown "$OUT/${SPLIT}_rgb_tracks_brier.md"
done
