#!/usr/bin/env bash
# Copy a sweep's records (OUT/{robust,plain}/{clean,challenge}/records.jsonl) into records/ as
# gzip, and write the report (tables, plots) of each recipe next to them.
#   bash docs/results/libero_challenge/save.sh OUT
set -euo pipefail
OUT=${1:?usage: save.sh OUT}
HERE=$(dirname "$0")
G=${GLOVLA:-glovla}
for f in "$OUT"/*/*/records.jsonl; do
  rel=${f#"$OUT/"}; rel=${rel%/records.jsonl}
  mkdir -p "$HERE/records/$(dirname "$rel")"
  gzip -9nc "$f" > "$HERE/records/$rel.jsonl.gz.tmp" && mv "$HERE/records/$rel.jsonl.gz.tmp" "$HERE/records/$rel.jsonl.gz"
done
for recipe in robust plain; do
  dirs=$(ls -d "$OUT/$recipe"/*/ 2>/dev/null || true)
  [ -n "$dirs" ] && $G report $dirs --out "$HERE/$recipe" --json > /dev/null
done
ls -la "$HERE"/records/*/
