#!/usr/bin/env bash
# The LIBERO-Challenge protocol and the recipe ablation, in priority order, every stage resumable:
# rerun the script after a crash or a stop and it runs only the episodes not yet recorded.
#
#   bash docs/results/libero_challenge/sweep.sh OUT [STAGE...]     (from the repository root)
#
# Run it from a checkout of a fixed revision (a git worktree), so edits do not change code under
# a running sweep; the revision is written to OUT/revision.txt. Policies: the shipped sets
# (robust recipe: src/glovla/assets/policies/libero_object; plain recipe: libero_object_plain).
# Cost on 2 cores (2 workers): roughly 1500 episodes per hour for the two methods together.
set -euo pipefail
OUT=${1:?usage: sweep.sh OUT [STAGE...]}; shift || true
STAGES=${*:-"easy0 clean1 challenge clean5 plain_easy plain_clean1"}
G=${GLOVLA:-glovla}
P=src/glovla/assets/policies
HERE=$(dirname "$0")
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
# Resume across machines: records committed under records/ seed an empty OUT (records.jsonl is
# append-only, and a rerun skips what it holds); save.sh copies them back.
for gz in "$HERE"/records/*/*.jsonl.gz; do
  [ -f "$gz" ] || continue
  rel=${gz#"$HERE/records/"}; dir="$OUT/${rel%.jsonl.gz}"
  [ -s "$dir/records.jsonl" ] || { mkdir -p "$dir"; gzip -dc "$gz" > "$dir/records.jsonl"; }
done
both() {  # both() RECIPE_SET OUT_DIR ARGS...: FullVLA and GloVLA with the same policies, one call
  local set=$1 dir=$2; shift 2
  local rc=0
  $G eval --method glovla fullvla --policy "ckpt:$P/$set" "ckpt:$P/$set/full" --workers 2 --out "$dir" "$@" || rc=$?
  # exit 3: the stage ran but some episodes errored; a rerun retries them, so go on
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
}
for s in $STAGES; do
  echo "== stage $s ($(date -u +%H:%M:%S))"
  case $s in
    easy0)        both libero_object "$OUT/robust/challenge" --suite libero_challenge --scenes easy --runs 1 --episodes 1 ;;
    clean1)       both libero_object "$OUT/robust/clean" --runs 1 --episodes 10 ;;
    challenge)    both libero_object "$OUT/robust/challenge" --suite libero_challenge --runs 1 --episodes 5 ;;
    clean5)       both libero_object "$OUT/robust/clean" --runs 5 --episodes 10 ;;
    plain_easy)   both libero_object_plain "$OUT/plain/challenge" --suite libero_challenge --scenes easy --runs 1 --episodes 2 ;;
    plain_clean1) both libero_object_plain "$OUT/plain/clean" --runs 1 --episodes 10 ;;
    *) echo "unknown stage $s"; exit 2 ;;
  esac
done
echo "== done ($(date -u +%H:%M:%S))"
