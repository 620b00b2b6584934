#!/usr/bin/env bash
# Labelled variant (not the main result): FullVLA, grasp and place trained on demos from the
# randomized-look simulator (glovla demos generate --randomize, glovla.randomization), otherwise
# as the shipped libero_object set (50 demos per task, 64 px, r_b 0.30, robust recipe, 3000 steps).
# Every step resumes on rerun. From the repository root:
#
#   bash docs/results/libero_challenge/variants/randomized/run.sh OUT
#
# Cost on 2 cores (estimate): demos ~50 min, training ~40 min (two at a time, one thread each),
# evaluation ~35 min (clean 1 x 10 and the easy tier at init 0, both methods).
set -euo pipefail
OUT=${1:?usage: run.sh OUT}
G=${GLOVLA:-glovla}
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
TASKS="alphabet_soup cream_cheese salad_dressing bbq_sauce ketchup tomato_sauce butter milk chocolate_pudding orange_juice"
for t in $TASKS; do
  [ -f "$OUT/demos/${t}_demo.hdf5" ] || $G demos generate --task $t --num 50 --out "$OUT/demos" --image-size 64 --workers 2 --randomize
done
[ -f "$OUT/clips/manifest.json" ] || $G extract --demos "$OUT"/demos/*_demo.hdf5 --out "$OUT/clips" --r-b 0.30
. "$(dirname "$0")/../../../lib.sh"
train_three "$OUT/clips/grasp_clips.hdf5" "$OUT/clips/place_clips.hdf5" "$OUT"/demos/*_demo.hdf5
eval_both --out "$OUT/eval/clean" --runs 1 --episodes 10
eval_both --out "$OUT/eval/challenge" --suite libero_challenge --scenes easy --runs 1 --episodes 1
$G report "$OUT/eval/clean" "$OUT/eval/challenge" --out "$OUT/report"
