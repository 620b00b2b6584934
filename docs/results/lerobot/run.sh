#!/usr/bin/env bash
# An ACT policy trained by LeRobot's own trainer (lerobot-train) on a dataset exported by
# `glovla demos export`, then driven through `glovla eval` as `lerobot:PATH` in GloVLA and FullVLA
# episodes. Runs in LeRobot's environment (`make lerobot-venv`); each step is skipped when its
# output exists. From the repository root:
#
#   bash docs/results/lerobot/run.sh DEMO_FILE OUT      # e.g. runs/demos/alphabet_soup_demo.hdf5
#
# Cost on 2 cores (measured): export ~40 s, 1000 training steps ~10 min (one thread: with
# more threads than cores it ran at ~10 s/step), evaluation ~5 min.
set -euo pipefail
DEMOS=${1:?usage: run.sh DEMO_FILE OUT}
OUT=${2:?usage: run.sh DEMO_FILE OUT}
VENV=${LEROBOT_VENV:-.venv-lerobot}
mkdir -p "$OUT"
git rev-parse HEAD >> "$OUT/revision.txt"
[ -f "$OUT/data/meta/info.json" ] || "$VENV/bin/glovla" demos export "$DEMOS" --out "$OUT/data"
[ -d "$OUT/act/checkpoints/last" ] || OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 "$VENV/bin/lerobot-train" --policy.type=act \
  --dataset.repo_id=local/glovla --dataset.root="$OUT/data" --dataset.video_backend=pyav \
  --policy.device=cpu --policy.push_to_hub=false --policy.dim_model=128 --policy.dim_feedforward=256 \
  --policy.n_encoder_layers=2 --policy.n_decoder_layers=1 --policy.chunk_size=10 --policy.n_action_steps=10 \
  --policy.pretrained_backbone_weights=null --policy.optimizer_lr=1e-4 --policy.optimizer_lr_backbone=1e-4 \
  --batch_size=8 --num_workers=0 --steps=1000 --save_freq=1000 --log_freq=100 --wandb.enable=false --seed=0 \
  --output_dir="$OUT/act"
CK="$OUT/act/checkpoints/last/pretrained_model"
# our demos are rendered with the faithful profile: evaluate with the look the policy was trained on
OMP_NUM_THREADS=1 "$VENV/bin/glovla" eval --method glovla fullvla --policy "lerobot:$CK" "lerobot:$CK" \
  --tasks alphabet_soup --runs 1 --episodes 5 --image-size 64 --render-profile faithful --workers 1 --out "$OUT/eval"
