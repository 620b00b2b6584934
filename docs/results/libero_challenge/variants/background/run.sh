#!/usr/bin/env bash
# Labelled variant (not the main result): the robust_bg recipe - the robust recipe plus background
# replacement (the arena's pixels, from the demos' own segmentation masks, replaced by procedural
# textures on half the images) - for FullVLA, grasp and place alike. Everything else as the shipped
# libero_object set: the same 500 standard-scene demos (50 per task, 64 px, seed 0), clips with
# r_b 0.30, 3000 steps, batch 64, one thread. Every step resumes on rerun. From the repository root:
#
#   bash docs/results/libero_challenge/variants/background/run.sh OUT [STAGE ...]
#
# Stages (default: all, in this order): demos, masks, train, looks (the validation that chooses
# between the recipes without LIBERO-Challenge: 5 held-out looks, glovla.randomization's
# validation_look, x 10 tasks x init states 0-1, both methods), looks_main (the same episodes with
# the shipped robust-recipe policies), clean1 (clean, init states 0-9, both methods), easy0 (the
# easy tier at init state 0), clean5 (Table I's 5 runs x 10), challenge (all 50 scenes x init
# states 0-4); looks_both, challenge_both, clean5_both: GloVLA alone with both handoffs where the
# demos are (--transport handoff=clearance place_height=release; FullVLA has no handoff, so its
# records of the stages above pair with them). WORKERS (default 2) sets the processes of demos,
# masks and eval. snapshot: the clean5 and challenge stages' records so far, gzipped next to this
# script (clean5_partial.jsonl.gz, challenge_partial.jsonl.gz, and partial.sha256 with the sha256
# of OUT/ckpt's three models; to commit at the end of a session); on a fresh machine each stage
# starts from its file (from records/robust_bg/ once complete) when OUT has no records of its
# own, and resumes - only if OUT/ckpt holds the same weights (the records name the checkpoints by
# path, the same OUT, /work/glovla_runs/bg here, which a rebuild shares: its weights are not the
# same). save: the complete clean and
# challenge records, gzipped into docs/results/libero_challenge/records/robust_bg/, and their
# report (Tables I-III, failures, cost, plots) into docs/results/libero_challenge/robust_bg/.
#
# Cost on 2 free cores (estimate): demos ~1 h (~7-8 s a demo with 2 workers: chocolate pudding's and
# orange juice's 50 each took 6-7 min on free cores, 2026-12-21; 18-26 s with other jobs on the cores;
# 87 % of it the two camera frames per step), masks ~30 min (85k steps x 2 segmentation renders x ~20 ms / 2), training ~60 min (the three
# side by side, 3 x 3000 steps at ~0.4 s of a core each), looks and looks_main ~15 min each, clean1 ~10
# min, easy0 ~25 min, clean5 ~45 min, challenge ~4.5 h.
set -euo pipefail
OUT=${1:?usage: run.sh OUT [STAGE ...]}
shift
STAGES=${*:-demos masks train looks looks_main clean1 easy0 clean5 challenge}
G=${GLOVLA:-glovla}
W=${WORKERS:-2}
mkdir -p "$OUT"
case "$STAGES" in snapshot|save) ;; *) git rev-parse HEAD >> "$OUT/revision.txt" ;; esac  # the revision of every run
TASKS="alphabet_soup cream_cheese salad_dressing bbq_sauce ketchup tomato_sauce butter milk chocolate_pudding orange_juice"
TRAIN_FLAGS="--augment robust_bg"
. "$(dirname "$0")/../../../lib.sh"
glovla_both() {  # GloVLA with both handoffs; exit 3 (some errors) is kept going
  local rc=0 P="$OUT/ckpt"
  $G eval --method glovla --policy "grasp=ckpt:$P/grasp,place=ckpt:$P/place" \
    --transport handoff=clearance place_height=release --workers "$W" "$@" || rc=$?
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
}
HERE="$(cd "$(dirname "$0")" && pwd)"
weights() { (cd "$OUT/ckpt" && sha256sum grasp/model.safetensors place/model.safetensors full/model.safetensors); }
seed() {  # seed STAGE DIR: a fresh OUT starts from the committed records of the same weights (complete, else partial)
  local R="$OUT/eval/$2/records.jsonl" S="$HERE/$1_partial.jsonl.gz"
  [ ! -f "$HERE/../../records/robust_bg/$2.jsonl.gz" ] || S="$HERE/../../records/robust_bg/$2.jsonl.gz"
  [ ! -s "$R" ] && [ -f "$S" ] || return 0
  if ! diff -q <(weights) "$HERE/partial.sha256" >/dev/null; then
    echo "run.sh: $S was made with other weights than $OUT/ckpt holds (partial.sha256); not seeding" >&2
    return 0
  fi
  mkdir -p "$(dirname "$R")"; zcat "$S" > "$R.tmp" && mv "$R.tmp" "$R"
  echo "seeded $R with $(wc -l < "$R") records from $S"
}
for stage in $STAGES; do
  echo "== stage $stage ($(date -u +%H:%M:%S))"
  case $stage in
    demos)
      for t in $TASKS; do
        [ -f "$OUT/demos/${t}_demo.hdf5" ] || $G demos generate --task $t --num 50 --out "$OUT/demos" --image-size 64 --workers "$W"
      done ;;
    masks) $G demos masks "$OUT"/demos/*_demo.hdf5 --workers "$W" ;;
    train)
      [ -f "$OUT/clips/manifest.json" ] || $G extract --demos "$OUT"/demos/*_demo.hdf5 --out "$OUT/clips" --r-b 0.30
      train_three "$OUT/clips/grasp_clips.hdf5" "$OUT/clips/place_clips.hdf5" "$OUT"/demos/*_demo.hdf5 ;;
    looks) eval_both --out "$OUT/eval/looks" --suite validation_looks --runs 1 --episodes 2 --workers "$W" ;;
    looks_main)
      M=src/glovla/assets/policies/libero_object rc=0
      $G eval --method glovla fullvla --policy "ckpt:$M" "ckpt:$M/full" --out "$OUT/eval/looks_main" \
        --suite validation_looks --runs 1 --episodes 2 --workers "$W" || rc=$?
      [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc ;;
    clean1) eval_both --out "$OUT/eval/clean" --runs 1 --episodes 10 --workers "$W" ;;
    easy0) eval_both --out "$OUT/eval/challenge" --suite libero_challenge --scenes easy --runs 1 --episodes 1 --workers "$W" ;;
    clean5) seed clean5 clean; eval_both --out "$OUT/eval/clean" --runs 5 --episodes 10 --workers "$W" ;;
    challenge)
      seed challenge challenge
      eval_both --out "$OUT/eval/challenge" --suite libero_challenge --runs 1 --episodes 5 --workers "$W" ;;
    snapshot)
      for pair in clean5:clean challenge:challenge; do
        R="$OUT/eval/${pair#*:}/records.jsonl" S="$HERE/${pair%%:*}_partial.jsonl.gz"
        [ -s "$R" ] || continue
        gzip -c "$R" > "$S.tmp" && mv "$S.tmp" "$S"
        echo "$(zcat "$S" | wc -l) records -> $S"
      done
      weights > "$HERE/partial.sha256.tmp" && mv "$HERE/partial.sha256.tmp" "$HERE/partial.sha256" ;;
    save)  # complete records -> ../../records/robust_bg/{clean,challenge}.jsonl.gz, report -> ../../robust_bg
      seed clean5 clean; seed challenge challenge
      R="$HERE/../../records/robust_bg"; mkdir -p "$R"
      for s in clean challenge; do
        gzip -9nc "$OUT/eval/$s/records.jsonl" > "$R/$s.jsonl.gz.tmp" && mv "$R/$s.jsonl.gz.tmp" "$R/$s.jsonl.gz"
        echo "$(zcat "$R/$s.jsonl.gz" | wc -l) records -> $R/$s.jsonl.gz"
      done
      $G report "$OUT/eval/clean" "$OUT/eval/challenge" --out "$HERE/../../robust_bg" --json > /dev/null ;;
    looks_both) glovla_both --out "$OUT/eval/looks_both" --suite validation_looks --runs 1 --episodes 2 ;;
    challenge_both) glovla_both --out "$OUT/eval/challenge_both" --suite libero_challenge --runs 1 --episodes 5 ;;
    clean5_both) glovla_both --out "$OUT/eval/clean_both" --runs 5 --episodes 10 ;;
    *) echo "unknown stage $stage" >&2; exit 2 ;;
  esac
done
