#!/usr/bin/env bash
# The LIBERO-Plus object suite, all 2518 variants x both methods, with the shipped robust
# policies; resumable (a rerun runs only what OUT/records.jsonl lacks).
#   bash docs/results/libero_plus/run_full.sh OUT      (from the repository root; a fixed worktree)
# Records committed in records/full.jsonl.gz seed an empty OUT (those made with other weights
# than the checkpoints hold, or without a fingerprint of them, are run again); save with
#   gzip -9nc OUT/records.jsonl > docs/results/libero_plus/records/full.jsonl.gz
# Cost on 2 cores (2 workers): about 1000 episodes per hour for the two methods together.
set -euo pipefail
OUT=${1:?usage: run_full.sh OUT}
G=${GLOVLA:-glovla}
HERE=$(dirname "$0")
P=src/glovla/assets/policies/libero_object
mkdir -p "$OUT"; git rev-parse HEAD >> "$OUT/revision.txt"
if [ ! -s "$OUT/records.jsonl" ] && [ -f "$HERE/records/full.jsonl.gz" ]; then
  gzip -dc "$HERE/records/full.jsonl.gz" > "$OUT/records.jsonl"
fi
$G eval --suite libero_plus_object --method glovla fullvla --policy "ckpt:$P" "ckpt:$P/full" \
  --workers 2 --out "$OUT" || [ $? -eq 3 ]
