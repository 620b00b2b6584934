#!/usr/bin/env bash
# Labelled variant (beyond the paper): GloVLA with the clearance-aware grasp handoff
# (--transport handoff=clearance, glovla.control.handoff) and the main result's shipped policies
# (src/glovla/assets/policies/libero_object), at the main result's protocol. FullVLA does not use
# a handoff, so its main records stand for it; compare.py pairs the episodes. Every stage resumes
# on rerun. From the repository root of a fixed revision:
#
#   bash docs/results/libero_challenge/variants/clearance_handoff/run.sh OUT [STAGE...]
#
# TRANSPORT (default "handoff=clearance") holds the --transport overrides; both handoffs of the
# README's section: TRANSPORT="handoff=clearance place_height=release".
#
# Cost on 2 cores (2 workers, estimate from ~3 s per GloVLA episode and worker): clean1 100
# episodes ~3 min, easy0 300 ~8 min, challenge 2500 ~1.1 h, clean5 500 ~13 min.
set -euo pipefail
OUT=${1:?usage: run.sh OUT [STAGE...]}; shift || true
STAGES=${*:-"clean1 easy0 challenge clean5"}
G=${GLOVLA:-glovla}
read -r -a TRANSPORT_ARGS <<< "${TRANSPORT:-handoff=clearance}"
P=src/glovla/assets/policies/libero_object
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
glovla_clearance() {  # glovla_clearance OUT_DIR ARGS...; exit 3 (some episodes errored) goes on
  local dir=$1 rc=0; shift
  $G eval --method glovla --policy "ckpt:$P" --transport "${TRANSPORT_ARGS[@]}" --workers 2 --out "$dir" "$@" || rc=$?
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
}
for s in $STAGES; do
  echo "== stage $s ($(date -u +%H:%M:%S))"
  case $s in
    clean1)    glovla_clearance "$OUT/clean" --runs 1 --episodes 10 ;;
    easy0)     glovla_clearance "$OUT/challenge" --suite libero_challenge --scenes easy --runs 1 --episodes 1 ;;
    challenge) glovla_clearance "$OUT/challenge" --suite libero_challenge --runs 1 --episodes 5 ;;
    clean5)    glovla_clearance "$OUT/clean" --runs 5 --episodes 10 ;;
    *) echo "unknown stage $s" >&2; exit 2 ;;
  esac
done
