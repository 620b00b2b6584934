#!/usr/bin/env bash
# The paper's three studies on alphabet soup at the issue's sizes, each a resumable `glovla study`
# plan (kill it and rerun the same line to go on). From the repository root:
#
#   bash docs/results/studies/run.sh OUT [STUDY ...]       # default: offsets data-efficiency radius
#   bash docs/results/studies/run.sh OUT snapshot          # gzip each study's records so far (to commit)
#
# snapshot writes OUT/<study>/eval/records.jsonl to <study>/records_partial.jsonl.gz next to this
# script; a study whose OUT holds no records starts from that file (a fresh machine). The records
# name their policies' weights by fingerprint, so those made with other weights (the trainings of
# data-efficiency and radius, redone on another machine) are run again and only the offsets study's
# (the shipped set) carry over.
# Environment: AUGMENT (the training recipe of every policy the studies train; default robust, the
# shipped set's), DEMOS (a 50-demo alphabet soup file to take the source demos from, with masks if
# AUGMENT replaces backgrounds; default: the studies record their own), POLICY (the offsets study's
# GloVLA set; default: the shipped libero_object), WORKERS (default 2).
# Conditions: clean and the first easy LIBERO-Challenge scene of each type (the studies' default),
# the same for every cell. Protocol: data efficiency 5 runs x 10 episodes per cell and condition
# (as the paper), the two ablations 1 run x 10 episodes (init states 0-9).
# Cost on 2 free cores (the dry runs' estimates at 2-core rates): offsets 1980 GloVLA episodes,
# ~1.1 h; data efficiency 9 trainings of 3000 steps (~19 min each, two at a time) + 1800 episodes,
# ~3 h; radius 16 trainings + 480 episodes, ~3 h.
set -euo pipefail
OUT=${1:?usage: run.sh OUT [STUDY ...]}
shift
STUDIES=${*:-offsets data-efficiency radius}
G=${GLOVLA:-glovla}
W=${WORKERS:-2}
A=${AUGMENT:-robust}
mkdir -p "$OUT"
[ "$STUDIES" = snapshot ] || git rev-parse HEAD >> "$OUT/revision.txt"
DEMO_FLAGS=()
[ -z "${DEMOS:-}" ] || DEMO_FLAGS=(--demos "$DEMOS")
HERE="$(cd "$(dirname "$0")" && pwd)"
dir_of() { case $1 in data-efficiency) echo data_efficiency ;; *) echo "$1" ;; esac; }
if [ "$STUDIES" = snapshot ]; then
  for study in offsets data-efficiency radius; do
    d=$(dir_of $study); R="$OUT/$d/eval/records.jsonl"
    [ -s "$R" ] || continue
    mkdir -p "$HERE/$d"; gzip -9nc "$R" > "$HERE/$d/records_partial.jsonl.gz.tmp"
    mv "$HERE/$d/records_partial.jsonl.gz.tmp" "$HERE/$d/records_partial.jsonl.gz"
    echo "$(wc -l < "$R") records -> $HERE/$d/records_partial.jsonl.gz"
  done
  exit 0
fi
for study in $STUDIES; do
  R="$OUT/$(dir_of $study)/eval/records.jsonl" S="$HERE/$(dir_of $study)/records_partial.jsonl.gz"
  if [ ! -s "$R" ] && [ -f "$S" ]; then
    mkdir -p "$(dirname "$R")"; gzip -dc "$S" > "$R.tmp" && mv "$R.tmp" "$R"
    echo "seeded $R with $(wc -l < "$R") records from $S"
  fi
  echo "== study $study ($(date -u +%H:%M:%S))"
  rc=0
  case $study in
    offsets) $G study offsets ${POLICY:+--policy "$POLICY"} --runs 1 --episodes 10 --workers "$W" --out "$OUT/offsets" || rc=$? ;;
    data-efficiency) $G study data-efficiency "${DEMO_FLAGS[@]}" --augment "$A" --runs 5 --episodes 10 --workers "$W" \
      --out "$OUT/data_efficiency" || rc=$? ;;
    radius) $G study radius "${DEMO_FLAGS[@]}" --augment "$A" --runs 1 --episodes 10 --workers "$W" --out "$OUT/radius" || rc=$? ;;
    *) echo "unknown study $study" >&2; exit 2 ;;
  esac
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc   # 3: some episodes ended in an error (a rerun retries them)
done
