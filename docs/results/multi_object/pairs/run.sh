#!/usr/bin/env bash
# Two-object tasks, both methods trained on the same pair demos (10 expert demos per pair, init
# states 0-9, 64 px): FullVLA on the whole demos, GloVLA's grasp and place policies on the clips
# cut per target from them (glovla extract cuts a pair demo at each change of target). Evaluated
# on init states 10-39 (runs 1-3 x 10 episodes, held out of the demos and of the place-point
# choice, which used init states 0-1). Every step resumes on rerun. From the repository root:
#
#   bash docs/results/multi_object/pairs/run.sh OUT
#
# Cost on 2 cores (estimate): demos ~1.5 h (30-50 s each on a free core, one worker), training
# ~1 h (the three side by side), evaluation ~50 min (300 episodes per method).
set -euo pipefail
OUT=${1:?usage: run.sh OUT}
G=${GLOVLA:-glovla}
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
PAIRS="alphabet_soup+salad_dressing cream_cheese+alphabet_soup salad_dressing+ketchup bbq_sauce+chocolate_pudding
ketchup+bbq_sauce tomato_sauce+milk butter+tomato_sauce milk+cream_cheese chocolate_pudding+orange_juice orange_juice+butter"
for t in $PAIRS; do
  [ -f "$OUT/demos/${t}_demo.hdf5" ] || $G demos generate --task "$t" --num 10 --out "$OUT/demos" --image-size 64 --workers "${DEMO_WORKERS:-2}"
done
[ -f "$OUT/clips/manifest.json" ] || $G extract --demos "$OUT"/demos/*_demo.hdf5 --out "$OUT/clips" --r-b 0.30
. "$(dirname "$0")/../../lib.sh"
train_three "$OUT/clips/grasp_clips.hdf5" "$OUT/clips/place_clips.hdf5" "$OUT"/demos/*_demo.hdf5
eval_both --tasks pairs --first-run 1 --runs 3 --episodes 10 --out "$OUT/eval"
$G report "$OUT/eval" --out "$OUT/report"
