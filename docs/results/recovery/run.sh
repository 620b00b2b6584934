#!/usr/bin/env bash
# Local recovery (transport recovery=2) on the 49 LIBERO-Challenge easy-tier episodes (init state 0)
# that GloVLA failed in the main sweep without recovery; the same episodes (seed, init state, scene).
#   bash docs/results/recovery/run.sh OUT        (from the repository root)
set -euo pipefail
OUT=${1:?usage: run.sh OUT}
G=${GLOVLA:-glovla}
P=src/glovla/assets/policies/libero_object
mkdir -p "$OUT"; git rev-parse HEAD >> "$OUT/revision.txt"
while read -r task scenes; do
  # shellcheck disable=SC2086
  $G eval --method glovla --policy "ckpt:$P" --suite libero_challenge --tasks "$task" --scenes $scenes \
    --runs 1 --episodes 1 --transport recovery=2 --workers 2 --out "$OUT" --json > /dev/null || [ $? -eq 3 ]
done < "$(dirname "$0")/easy0_glovla_failures.txt"
