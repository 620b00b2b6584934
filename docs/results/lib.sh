# Steps shared by the run scripts under docs/results/ (sourced, not run). Each step resumes on
# rerun. Needs G (the glovla command) and OUT (the run's output directory); TRAIN_FLAGS adds
# flags to every training (e.g. "--encoder efficientnet_lite0").

train_policy() {  # train_policy NAME DATA...: 3000 steps, robust recipe, one thread; resumes
  local name=$1; shift
  # shellcheck disable=SC2086 # TRAIN_FLAGS is a list of flags
  $G train --out "$OUT/ckpt/$name" --steps 3000 --threads 1 --augment robust ${TRAIN_FLAGS:-} --data "$@"
}

train_three() {  # train_three GRASP_CLIPS PLACE_CLIPS FULL_DATA...: the three side by side (one thread each;
  # on 2 cores no core idles while FullVLA, the longest, trains alone); fails if any fails
  local grasp=$1 place=$2; shift 2
  train_policy grasp "$grasp" & local g=$!
  train_policy place "$place" & local p=$!
  train_policy full "$@" & local f=$!
  local rc=0
  wait $g || rc=$?; wait $p || rc=$?; wait $f || rc=$?
  return $rc
}

eval_both() {  # eval_both EVAL FLAGS...: GloVLA and FullVLA with the three policies; exit 3 (some errors) is kept going
  local rc=0 P="$OUT/ckpt"
  $G eval --method glovla fullvla --policy "grasp=ckpt:$P/grasp,place=ckpt:$P/place" "ckpt:$P/full" \
    --workers 2 "$@" || rc=$?
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || exit $rc
}
