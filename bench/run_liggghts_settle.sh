#!/usr/bin/env bash
# The LIGGGHTS peer of bench_dem_settle: tests/data/liggghts/bed.in (1800 spheres,
# D = 5 mm, 10D x 10D x 40D periodic in x and y, Hertz-Mindlin with history, floor at z = 0,
# E = 5e7, nu = 0.4, e = 0.8, mu = 0.5, rho = 2500, dt = 5e-6), run for a fixed number of steps
# instead of "until settled", on 1 and 2 MPI processes, REPS times each.
#
# The deck is used as it is up to the insertion ("run 1" + "unfix ins"); its settle loop is
# replaced by one "run STEPS", so both codes integrate the same problem for the same number of
# steps. particle-steps/s = 1800 x STEPS / LIGGGHTS's "Loop time" of that run (start-up and
# insertion excluded, as bench_dem_settle times only the steps).
#
# A second case, "dense": the deck's settled bed (bed.data) restarted with every sphere mobile,
# the same pair style, wall, gravity and integrator, for DENSE_STEPS (default 5000) steps: the
# contact-dominated end of settling (bench_dem_settle's BM_DemSettledBed).
#
# Usage: bench/run_liggghts_settle.sh [STEPS=150000] [REPS=3] [BENCH_DEM_SETTLE]
#   With the bench_dem_settle binary (3rd argument or $PORESIFT_BENCH) it is run in the same
#   session for the same steps and the ratios poresift / LIGGGHTS are printed. The two codes take
#   turns (each repetition: LIGGGHTS, then poresift, for each case and process count), so that
#   both see the same load on a shared machine; medians of REPS, and the median of the
#   repetitions' own ratios.
# Needs Debian's liggghts (apt-get install -y liggghts) and mpirun (Open MPI).
set -euo pipefail
STEPS=${1:-150000}
REPS=${2:-3}
BENCH=${3:-${PORESIFT_BENCH:-}}
HERE=$(cd "$(dirname "$0")" && pwd)
DECK=${LIGGGHTS_DECK:-$HERE/../tests/data/liggghts/bed.in}
LIG=${LIG:-$(command -v liggghts || true)}
if [ -z "$LIG" ]; then
  echo "run_liggghts_settle.sh: liggghts not found; install it with: apt-get install -y liggghts" >&2
  exit 1
fi
[ -f "$DECK" ] || { echo "run_liggghts_settle.sh: no deck at $DECK" >&2; exit 1; }

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# Everything up to and including "unfix ins", then the fixed-length run.
awk '{print} /^unfix ins/{exit}' "$DECK" > "$WORK/settle.in"
printf 'run %s\n' "$STEPS" >> "$WORK/settle.in"


DENSE_STEPS=${DENSE_STEPS:-5000}
DATA=$(dirname "$DECK")/bed.data
# The dense deck: bed.in's settings, the settled bed read back instead of inserted.
{
  awk '/^region +box/{exit} {print}' "$DECK" | grep -v '^variable  *\(nbed\|seed\|keth\|out\) '
  echo "read_data      $DATA"
  awk '/^neighbor/,/^fix  gravi/' "$DECK"
  echo "fix  integr all nve/sphere"
  echo "run $DENSE_STEPS"
} > "$WORK/dense.in"

median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }

# One LIGGGHTS run: deck, np, tag -> "loop_seconds atoms" (the last "Loop time": the timed run).
liggghts_run() {
  local deck=$1 np=$2 tag=$3 pre=""
  [ "$np" -gt 1 ] && pre="mpirun --allow-run-as-root --oversubscribe -np $np"
  (cd "$WORK" && $pre "$LIG" -in "$deck" -var out bed -log "log.$tag" -echo none -nocite > "out.$tag" 2>&1) || {
    echo "run_liggghts_settle.sh: LIGGGHTS failed ($deck, np=$np); last lines:" >&2; tail -20 "$WORK/out.$tag" >&2; exit 1; }
  awk '/^Loop time of/{t=$4; for (i = 2; i <= NF; i++) if ($i ~ /^atoms/) n = $(i-1)} END{print t, n}' "$WORK/out.$tag"
}
# One poresift repetition: filter, threads -> seconds. The output is parsed after the run (a
# parser started beside it, in a pipe, would take CPU from it).
poresift_run() {
  local line
  line=$("$BENCH" --steps "$STEPS" --dense-steps "$DENSE_STEPS" --reps 1 --benchmark_filter="^$1/threads:$2/")
  echo "$line" | python3 -c 'import json, sys; print(json.load(sys.stdin)["results"][0]["real_time_ns"] * 1e-9)'
}

declare -A LT PT
for r in $(seq 1 "$REPS"); do
  for np in 1 2; do
    read -r t atoms < <(liggghts_run dense.in "$np" "dense.np${np}_$r")
    LT[dense,$np]="${LT[dense,$np]:-} $t"
    [ -n "$BENCH" ] && PT[dense,$np]="${PT[dense,$np]:-} $(poresift_run BM_DemSettledBed "$np")"
    read -r t atoms < <(liggghts_run settle.in "$np" "settle.np${np}_$r")
    LT[settle,$np]="${LT[settle,$np]:-} $t"
    [ -n "$BENCH" ] && PT[settle,$np]="${PT[settle,$np]:-} $(poresift_run BM_DemSettle "$np")"
  done
  echo "repetition $r of $REPS done" >&2
done

for case in dense settle; do
  steps=$STEPS
  [ "$case" = dense ] && steps=$DENSE_STEPS
  for np in 1 2; do
    med=$(echo "${LT[$case,$np]}" | median)
    rate=$(awk -v s="$steps" -v t="$med" 'BEGIN{printf "%.4e", 1800*s/t}')
    echo "LIGGGHTS $case np=$np: 1800 atoms, $steps steps, loop time per rep [s]:${LT[$case,$np]}, median $med s -> particle-steps/s $rate"
    [ -z "$BENCH" ] && continue
    pmed=$(echo "${PT[$case,$np]}" | median)
    prate=$(awk -v s="$steps" -v t="$pmed" 'BEGIN{printf "%.4e", 1800*s/t}')
    read -ra l <<< "${LT[$case,$np]}"
    read -ra q <<< "${PT[$case,$np]}"
    per=""
    for i in "${!l[@]}"; do per="$per $(awk -v a="${l[$i]}" -v b="${q[$i]}" 'BEGIN{printf "%.2f", a/b}')"; done
    echo "poresift $case $np thread(s): time per rep [s]:${PT[$case,$np]}, median $pmed s -> particle-steps/s $prate"
    echo "ratio poresift/LIGGGHTS, $case, $np thread(s) vs np=$np: $(awk -v a="$med" -v b="$pmed" 'BEGIN{printf "%.2f", a/b}') (ratio of medians); per repetition:$per, median $(echo "$per" | median)"
  done
done
