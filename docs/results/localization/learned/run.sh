#!/usr/bin/env bash
# The learned localizer: train it, measure its own error, then GloVLA with it beside privileged GloVLA.
# Every step resumes on rerun. From the repository root:
#
#   bash docs/results/localization/learned/run.sh OUT [STAGES]
#
# STAGES (default: all): train error eval
# Cost on 2 cores, measured 2026-12-17 with the cores shared by 2-3 other jobs: frames 47 min
# (400 expert episodes, 1909 frames at 128 px, 2 workers), training ~20 min (1500 steps, width 16,
# 1 thread). Estimates: the error tables ~3 min (10 tasks x the held-out init states 40-49, one
# frame each; also for `depth`); the evaluations ~45 min, GloVLA only: clean 10 tasks x init
# states 40-49 (held out of the localizer's frames; privileged GloVLA ran them as Table I's run 4)
# and the 30 easy scenes x 10 tasks x init state 0 (the scenes were never rendered for training;
# the committed privileged challenge records hold the same episodes; the records' handoffs carry
# the localization error).
set -euo pipefail
OUT=${1:?usage: run.sh OUT [STAGES]}
shift || true
STAGES=${*:-train error eval}
G=${GLOVLA:-glovla}
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
P=src/glovla/assets/policies/libero_object
for stage in $STAGES; do
  case $stage in
    train) $G localizer train --out "$OUT/libero_object" --workers 2 ;;
    error)
      $G localizer error --localizer "learned:$OUT/libero_object" --inits 40-49 \
        --out "$OUT/error_heldout.jsonl" > "$OUT/error_heldout.md"
      $G localizer error --localizer depth --inits 40-49 --scenes clean \
        --out "$OUT/error_depth_clean.jsonl" > "$OUT/error_depth_clean.md" ;;
    eval)
      rc=0
      $G eval --method glovla --policy "ckpt:$P" --localizer "learned:$OUT/libero_object" --first-run 4 --runs 1 --episodes 10 \
        --workers 2 --out "$OUT/eval/clean" || rc=$?
      [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
      $G eval --method glovla --policy "ckpt:$P" --localizer "learned:$OUT/libero_object" --suite libero_challenge \
        --scenes easy --runs 1 --episodes 1 --workers 2 --out "$OUT/eval/challenge" || rc=$?
      [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc ;;
    *) echo "unknown stage $stage" >&2; exit 2 ;;
  esac
done
