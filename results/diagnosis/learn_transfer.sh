# Sourced by the diagnosis scripts: one reward-learning run, then Table 1's transfer
# on its reward (gravity, B = 200, the reward's seed). Skips a run whose result JSON
# exists; a learning run cut off goes on from its checkpoint (`darl learn` resumes).
#   learn_transfer <darl> <work dir> <result dir> <run name> <task> <seed> <darl learn flags...>
# writes <result dir>/<run>-learn.json and <result dir>/<run>.json. With ONLY=<run name>
# set, every other run is skipped (two copies of a script then run side by side).
learn_transfer() {
  local D=$1 W=$2 R=$3 run=$4 task=$5 seed=$6
  shift 6
  [ -f "$R/$run.json" ] && return 0
  [ -n "${ONLY:-}" ] && [ "$ONLY" != "$run" ] && return 0
  [ -f "$W/$run/learn.json" ] || "$D" learn --task "$task" --iterations 100 --seed "$seed" "$@" --out "$W/$run" --quiet
  cp "$W/$run/learn.json" "$R/$run-learn.json"
  "$D" transfer --task "$task" --perturb gravity --reward "$W/$run/reward.ensemble" --iters 200 --seed "$seed" \
    --out "$W/transfer-$run" --quiet | tail -1 > "$R/$run.json.tmp"
  mv "$R/$run.json.tmp" "$R/$run.json"
}
