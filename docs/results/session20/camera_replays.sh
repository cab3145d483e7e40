#!/usr/bin/env bash
# Session 20: the camera branch in metres (frontal_m) on the LiDAR-muted replays, against the
# default's pixel branch, branch.rgb:=false and Kalman CV (docs/results/session20/camera_rule.md).
# Usage: docs/results/session20/camera_replays.sh OUT_DIR CHECKPOINT {val|test}
# OUT_DIR holds session 19's replays (docs/results/session19/rgb_replays.sh OUT_DIR makes them).
set -euo pipefail
OUT=${1:?OUT_DIR}; C=${2:?CHECKPOINT}; SPLIT=${3:?val or test}
M=crossmodal_tracks_env_v5
N=$(python -c "import sys, torch; print(torch.load(sys.argv[1], weights_only=True).get('name', ''))" "$C")
SEEDS="9200001 9200002 9200003 9200004 9200005 9200006"
[ "$SPLIT" = test ] && SEEDS="9300001 9300002 9300003 9300004 9100001 9100002 9100003 9100004"
for S in $SEEDS; do
  [ -f "$OUT/cam_$S.json" ] || crossmodal-predict-bag "$OUT/rec$S/bag" --out "$OUT/cam_$S" --checkpoint "$C" \
      --mute /sensing/lidar/points --json "$OUT/cam_$S.json"
done
A=$(for S in $SEEDS; do printf '%s,' "$OUT/cam_$S.json"; done)
D=$(for S in $SEEDS; do printf '%s,' "$OUT/rgb_$S.json"; done)
B=$(for S in $SEEDS; do printf '%s,' "$OUT/mo_$S.json"; done)
P="$OUT/${SPLIT}_cam"
# every agent of the rgb cycles: the candidate against the default (pixel branch), top mode and brier
crossmodal-compare "$A" "$D" --view rgb --method-a "$N" --method-b $M --by class --markdown "${P}_vs_default_N=1.md"
crossmodal-compare "$A" "$D" --view rgb --method-a "$N" --method-b $M --metric brier_minFDE --by class \
    --markdown "${P}_vs_default_brier.md"
# ... against branch.rgb:=false (the tracks-only model on the same cycles) and Kalman CV
crossmodal-compare "$A" "$B" --view rgb --view-b motion_only --method-a "$N" --method-b $M --by class \
    --markdown "${P}_vs_tracks_N=1.md"
crossmodal-compare "$A" "$B" --view rgb --view-b motion_only --method-a "$N" --method-b $M --metric brier_minFDE \
    --by class --markdown "${P}_vs_tracks_brier.md"
crossmodal-compare "$A" "$A" --view rgb --method-a "$N" --method-b kalman_cv --by class --markdown "${P}_vs_kalman_cv.md"
crossmodal-compare "$A" "$A" --view rgb --method-a "$N" --method-b lane_following --by class \
    --markdown "${P}_vs_lane_following.md"
# the camera's own agents: what frontal_m served itself, against the tracks model on the same rows
crossmodal-compare "$A" "$B" --view rgb_own --view-b motion_only --method-a "$N" --method-b $M --by class \
    --markdown "${P}_own_vs_tracks_N=1.md"
