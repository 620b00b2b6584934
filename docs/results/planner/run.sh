#!/usr/bin/env bash
# GloVLA with the shipped policies on the 6 easy obstruction scenes x 10 tasks x init state 0:
# the straight transport law (the paper's) against the clearance planner. Resumes on rerun.
# From the repository root:   bash docs/results/planner/run.sh OUT
# Cost on 2 cores: 120 episodes, ~15 min alone (1 worker; measured 13-17 s per episode with the
# cores shared by three other jobs).
set -euo pipefail
OUT=${1:?usage: run.sh OUT}
G=${GLOVLA:-glovla}
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
P=src/glovla/assets/policies/libero_object
for planner in straight clearance; do
  rc=0
  $G eval --method glovla --policy ckpt:$P --suite libero_challenge \
    --scenes obstruction-1 obstruction-2 obstruction-3 obstruction-4 obstruction-5 obstruction-6 \
    --runs 1 --episodes 1 --transport planner=$planner --workers 1 --out "$OUT/$planner" || rc=$?
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
done
$G report "$OUT/straight" "$OUT/clearance" --out "$OUT/report"
