#!/usr/bin/env bash
# Make the robust_bg policies the shipped libero_object set: copy each role's checkpoint (config,
# weights, loss plot; not the optimizer or resume state) from OUT/ckpt over
# src/glovla/assets/policies/libero_object, then pin their actions on the probe input for
# tests/policies/test_small_vla.py. From the repository root, with the revision that trained them:
#
#   bash docs/results/libero_challenge/variants/background/ship.sh OUT
set -euo pipefail
OUT=${1:?usage: ship.sh OUT}
DST=src/glovla/assets/policies/libero_object
PY=${PY:-.venv/bin/python}
for role in grasp place full; do
  src="$OUT/ckpt/$role"
  grep -q '"step": 3000' "$src/config.json" || { echo "ship.sh: $src is not a finished 3000-step training" >&2; exit 1; }
  for f in config.json model.safetensors loss.png; do
    cp "$src/$f" "$DST/$role/$f.tmp" && mv "$DST/$role/$f.tmp" "$DST/$role/$f"
  done
done
$PY tests/policies/data/shipped_actions.py
du -sh src/glovla/assets
