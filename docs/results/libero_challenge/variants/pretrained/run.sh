#!/usr/bin/env bash
# Labelled variant (not the main result): FullVLA, grasp and place with a frozen ImageNet-pretrained
# EfficientNet-Lite0 trunk as each camera's encoder (glovla train --encoder efficientnet_lite0,
# extra 'encoder'), trained on the randomized-look variant's demos and clips, so that the two
# variants differ only in the encoder (robust recipe, 3000 steps, batch 64, one thread each).
# Every step resumes on rerun. From the repository root:
#
#   bash docs/results/libero_challenge/variants/pretrained/run.sh RAND_OUT OUT
#
# RAND_OUT is the output directory of ../randomized/run.sh (its demos/ and clips/ are read).
# Cost on 2 cores (estimate): training ~2 h (the trunk costs ~0.7 s per step of 64 x 2 images),
# evaluation ~40 min (clean 1 x 10 and the easy tier at init 0, both methods).
set -euo pipefail
RAND=${1:?usage: run.sh RAND_OUT OUT}
OUT=${2:?usage: run.sh RAND_OUT OUT}
G=${GLOVLA:-glovla}
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
. "$(dirname "$0")/../../../lib.sh"
TRAIN_FLAGS="--encoder efficientnet_lite0"
train_three "$RAND/clips/grasp_clips.hdf5" "$RAND/clips/place_clips.hdf5" "$RAND"/demos/*_demo.hdf5
eval_both --out "$OUT/eval/clean" --runs 1 --episodes 10
eval_both --out "$OUT/eval/challenge" --suite libero_challenge --scenes easy --runs 1 --episodes 1
$G report "$OUT/eval/clean" "$OUT/eval/challenge" --out "$OUT/report"
