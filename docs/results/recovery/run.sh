#!/usr/bin/env bash
# Local recovery on LIBERO-Challenge easy-tier episodes (init state 0) that GloVLA failed without it;
# the same episodes (seed, init state, scene) again, GloVLA with the recovery settings in TRANSPORT.
#   bash docs/results/recovery/run.sh OUT [LIST]        (from the repository root)
# LIST: lines "task scene ..." (init state 0; default easy0_glovla_failures.txt: the robust set's 49
# failures) or "task@INIT scene ..." (that init state; failure_list.py writes them);
# TRANSPORT (default "recovery=2"): the --transport settings, e.g. "recovery=2 grasp_check=closed";
# POLICY (default the shipped set); WORKERS (default 2).
set -euo pipefail
OUT=${1:?usage: run.sh OUT [LIST]}
LIST=${2:-$(dirname "$0")/easy0_glovla_failures.txt}
G=${GLOVLA:-glovla}
P=${POLICY:-ckpt:src/glovla/assets/policies/libero_object}
mkdir -p "$OUT"; git rev-parse HEAD >> "$OUT/revision.txt"
echo "TRANSPORT=${TRANSPORT:-recovery=2} POLICY=$P LIST=$LIST" >> "$OUT/revision.txt"
while read -r task scenes; do
  init=0; case $task in *@*) init=${task#*@}; task=${task%@*} ;; esac
  # shellcheck disable=SC2086 # TRANSPORT and scenes are lists
  $G eval --method glovla --policy "$P" --suite libero_challenge --tasks "$task" --scenes $scenes \
    --runs 1 --first-run "$init" --episodes 1 --transport ${TRANSPORT:-recovery=2} --workers "${WORKERS:-2}" --out "$OUT" --json > /dev/null \
    || [ $? -eq 3 ]
done < "$LIST"
