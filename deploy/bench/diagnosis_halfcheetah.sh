#!/usr/bin/env bash
# The HalfCheetah gravity-transfer diagnosis (results/diagnosis/halfcheetah/): which
# factor moves DARL's reward consistency. Rows (issue 14):
# DARL rows use the paper's eta = 0.02 explicitly (the default became row d's).
#   a  DARL, the paper's 100 iterations                      (learn + B=50 transfer)
#   b  GAIL-E, 20 iterations                                 (learn + transfer)
#   c  DARL, 100 iterations, eta = 0                         (learn + transfer)
#   d  DARL, 100 iterations, eta x transition loss = 0.33    (learn + transfer)
#   e  a's members, D_learner_i over the memory buffer R      (reform + transfer)
#   f  a's members, Eq. 8-11 in logit space                   (reform + transfer)
#   g  a's ensemble, B = 200                                 (transfer)
#   h  DARL, 100 iterations, GAIL-E's schedule g_steps 1, d_steps 1
#   n  a's ensemble in the original robot (perturb none), B = 50: transfer or reward?
#   i  DARL, 100 iterations, each discriminator update on all 5 batches of its
#      iteration (--disc-data iteration) instead of the last one
# Every transfer run also gets `darl ensemble members` on its rounds 1, 10, 25 and B,
# with the expert demonstrations as a reference.
# Resumes: a row whose JSON is in results/diagnosis/halfcheetah/runs is not redone;
# a learned reward whose learn.json is there is not learned again. (a)'s rewards are
# where `darl compare --budget paper` looks for them (runs/compare/halfcheetah-learn).
# Usage: deploy/bench/diagnosis_halfcheetah.sh [path/to/darl] [seeds] [rows]
#   e.g. deploy/bench/diagnosis_halfcheetah.sh runs/bin/darl 3 "a e f n b h i c d g"
set -euo pipefail
DARL=${1:-runs/bin/darl}
SEEDS=${2:-3}
ROWS=${3:-a e f n b h i c d g}
TASK=halfcheetah
R=results/diagnosis/$TASK
L=runs/compare/$TASK-learn
LD=runs/diagnosis/$TASK-learn
T=runs/diagnosis/$TASK
mkdir -p "$R/runs" "$R/learn" "$R/members" "$L" "$LD" "$T"

log() { echo "[$(date +%H:%M:%S)] $*" | tee -a "$R/log.txt" >&2; }

# learn <dir> <seed> <darl learn flags...>: the reward of <dir>, learned once.
learn() {
  local dir=$1 seed=$2
  shift 2
  if [ ! -f "$dir/learn.json" ] || [ ! -f "$dir/reward.ensemble" ]; then
    log "learn $dir $*"
    nice -n 10 "$DARL" learn --task $TASK --seed "$seed" --out "$dir" --quiet "$@" > /dev/null
  fi
  cp "$dir/learn.json" "$R/learn/$(basename "$dir").json"
}

# transfer <row> <seed> <ensemble> <B> [perturb]: a fresh policy on it, and its
# members' diagnosis.
transfer() {
  local row=$1 seed=$2 ens=$3 b=$4 perturb=${5:-gravity}
  local json=$R/runs/$row-s$seed.json out=$T/$row-s$seed mem=$R/members/$row-s$seed
  if [ ! -f "$json" ]; then
    log "transfer $row seed $seed ($ens, B=$b, $perturb)"
    nice -n 10 "$DARL" transfer --task $TASK --perturb "$perturb" --reward "$ens" --iters "$b" \
      --seed "$seed" --out "$out" --quiet > /dev/null
    cp "$out/transfer.json" "$json"
    log "done $row seed $seed: $(python3 -c "import json,sys; r=json.load(open('$json')); print('RC', r['rc'], 'final return', round(r['final_return'],1))")"
  fi
  # (Re)made when missing or older than the expert reference in it.
  if ! grep -qs '"expert": *{' "$mem/members.json"; then
    nice -n 10 "$DARL" ensemble members "$ens" --run "$out" --rounds 1,10,25,$b \
      --out "$mem" > /dev/null
  fi
}

# eta for row d: eta x (our mean transition loss in a's seed-0 run) = 0.02 x 16.415
# (the paper's HalfCheetah product); computed once, then read from eta_d.txt.
eta_d() {
  [ -f "$R/eta_d.txt" ] && { cat "$R/eta_d.txt"; return 0; }
  python3 - "$L" <<'EOF' | tee "$R/eta_d.txt"
import glob, json, sys
xs = []
for p in glob.glob(sys.argv[1] + "/darl-i100-s0/metrics.jsonl"):
    for l in open(p):
        v = json.loads(l).get("reward") or {}
        if v.get("transition_mse") is not None:
            xs.append(v["transition_mse"])
if not xs:
    sys.exit("row d needs a finished row a (its transition losses)")
print(f"{0.02 * 16.415 / (sum(xs) / len(xs)):.4g}")
EOF
}

# Seed by seed, so that an interrupted script leaves whole seeds of every row.
for seed in $(seq 0 $((SEEDS - 1))); do
  for row in $ROWS; do
    a=$L/darl-i100-s$seed
    case $row in
      a) learn "$a" "$seed" --algo darl --iterations 100 --eta 0.02
         transfer a "$seed" "$a/reward.ensemble" 50 ;;
      b) learn "$L/gail-e-i20-s$seed" "$seed" --algo gail-e --iterations 20
         transfer b "$seed" "$L/gail-e-i20-s$seed/reward.ensemble" 50 ;;
      c) learn "$LD/c-eta0-s$seed" "$seed" --algo darl --iterations 100 --eta 0
         transfer c "$seed" "$LD/c-eta0-s$seed/reward.ensemble" 50 ;;
      d) eta=$(eta_d)
         learn "$LD/d-eta$eta-s$seed" "$seed" --algo darl --iterations 100 --eta "$eta"
         transfer d "$seed" "$LD/d-eta$eta-s$seed/reward.ensemble" 50 ;;
      e) learn "$a" "$seed" --algo darl --iterations 100 --eta 0.02
         "$DARL" ensemble reform "$a/reward.ensemble" --d-learner buffer \
           --out "$a/reward-buffer.ensemble" > /dev/null
         transfer e "$seed" "$a/reward-buffer.ensemble" 50 ;;
      f) learn "$a" "$seed" --algo darl --iterations 100 --eta 0.02
         "$DARL" ensemble reform "$a/reward.ensemble" --space logit \
           --out "$a/reward-logit.ensemble" > /dev/null
         transfer f "$seed" "$a/reward-logit.ensemble" 50 ;;
      g) learn "$a" "$seed" --algo darl --iterations 100 --eta 0.02
         transfer g "$seed" "$a/reward.ensemble" 200 ;;
      n) learn "$a" "$seed" --algo darl --iterations 100 --eta 0.02
         transfer n "$seed" "$a/reward.ensemble" 50 none ;;
      i) learn "$LD/i-iteration-s$seed" "$seed" --algo darl --iterations 100 --eta 0.02 --disc-data iteration
         transfer i "$seed" "$LD/i-iteration-s$seed/reward.ensemble" 50 ;;
      h) learn "$LD/h-g1d1-s$seed" "$seed" --algo darl --iterations 100 --eta 0.02 --g-steps 1 --d-steps 1
         transfer h "$seed" "$LD/h-g1d1-s$seed/reward.ensemble" 50 ;;
      *) echo "unknown row $row" >&2; exit 2 ;;
    esac
  done
done
