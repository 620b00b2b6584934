#!/usr/bin/env bash
# Local recovery (recovery=2) on the 22 easy-tier init-0 episodes robust_bg GloVLA failed (stage easy0
# of docs/results/libero_challenge/variants/background/run.sh); the same episodes (seed, init state, scene).
#   bash docs/results/recovery/run_robust_bg.sh OUT CKPT    (CKPT: that run's OUT/ckpt, with grasp/ and place/)
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
export MUJOCO_GL=egl PYOPENGL_PLATFORM=egl
OUT=${1:?usage: run_robust_bg.sh OUT CKPT}
mkdir -p $OUT; git rev-parse HEAD >> $OUT/revision.txt
B=${2:?usage: run_robust_bg.sh OUT CKPT}
while read -r task scenes; do
  ${GLOVLA:-glovla} eval --method glovla --policy "grasp=ckpt:$B/grasp,place=ckpt:$B/place" --suite libero_challenge \
    --tasks "$task" --scenes $scenes --runs 1 --episodes 1 --transport recovery=2 --workers 1 --out $OUT --json > /dev/null || [ $? -eq 3 ]
done <<'LIST'
butter visual-shift-3 visual-shift-4 visual-shift-5 visual-shift-6 illumination-2
cream_cheese visual-shift-3 visual-shift-4 visual-shift-5 visual-shift-6
salad_dressing visual-shift-3 visual-shift-4 visual-shift-5 visual-shift-6
tomato_sauce visual-shift-3 visual-shift-4 visual-shift-5 visual-shift-6
milk visual-shift-3 visual-shift-4 visual-shift-5 visual-shift-6
alphabet_soup distraction-3
LIST
echo done
