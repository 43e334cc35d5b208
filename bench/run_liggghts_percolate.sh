#!/usr/bin/env bash
# The LIGGGHTS peer of bench_percolate: tests/data/liggghts/percolate.in (its settled bed
# bed.data, 5000 fines of R = 6 and 7 inserted at random in [top, top + 2D], Hertz with tangential
# history, fix wall/gran floor, E = 5e7, nu = 0.4, e = 0.8, mu = 0.5, rho = 2500, dt = 5e-6, bed
# frozen, fine-fine and bed-bed pairs excluded, skin 1.0 d_f: the deck's tuned settings) run for T s
# on 1 and 2 MPI processes, REPS times, interleaved with bench_percolate on 1 and 2 threads for the
# same T, so that the load of this shared machine falls on both alike.
#
# fine-steps/s = 5000 x steps / LIGGGHTS's "Loop time" of the main run (start-up, read_data and
# insertion excluded, as bench_percolate times only the stepping). Medians of REPS. The fines of
# bench_percolate are those LIGGGHTS inserts on one process
# (tests/data/liggghts/fines_init_R{6,7}_np1.dump), so the np = 1 runs integrate the same fines;
# 2 processes insert others (same statistics).
#
# Usage: bench/run_liggghts_percolate.sh [T=1.0] [REPS=3] [BENCH_PERCOLATE]
#   BENCH_PERCOLATE (3rd argument or $PORESIFT_BENCH): the bench_percolate binary; without it only
#   LIGGGHTS runs. R_LIST (default "6 7") and NP_LIST (default "1 2") may be set in the environment;
#   BENCH_ARGS adds options to bench_percolate (e.g. "--scheme synchronized --limit-force").
# Needs Debian's liggghts and mpirun (Open MPI).
set -euo pipefail
T=${1:-1.0}
REPS=${2:-3}
BENCH=${3:-${PORESIFT_BENCH:-}}
R_LIST=${R_LIST:-"6 7"}
NP_LIST=${NP_LIST:-"1 2"}
BENCH_ARGS=${BENCH_ARGS:-}
HERE=$(cd "$(dirname "$0")" && pwd)
DECKDIR=${LIGGGHTS_DECK_DIR:-$HERE/../tests/data/liggghts}
LIG=${LIG:-$(command -v liggghts || true)}
[ -n "$LIG" ] || { echo "run_liggghts_percolate.sh: liggghts not found; install it with: apt-get install -y liggghts" >&2; exit 1; }
[ -f "$DECKDIR/percolate.in" ] || { echo "run_liggghts_percolate.sh: no deck at $DECKDIR" >&2; exit 1; }

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$DECKDIR/percolate.in" "$DECKDIR/bed.data" "$DECKDIR/bed.dump" "$WORK/"
STEPS=$(awk -v t="$T" 'BEGIN{printf "%d", t / 5e-6 + 0.5}')

median() { sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }
declare -A LIGR POR PHYS

for rep in $(seq 1 "$REPS"); do
  for R in $R_LIST; do
    for np in $NP_LIST; do
      pre=""
      [ "$np" -gt 1 ] && pre="mpirun --allow-run-as-root --oversubscribe -np $np"
      tag="R${R}_np${np}_$rep"
      (cd "$WORK" && $pre "$LIG" -in percolate.in -var R "$R" -var N 5000 -var T "$T" -var skinf 1.0 -var seed 49979687 \
          -var tag "$tag" -var odir . -log "log.$tag" -echo none -nocite > "out.$tag" 2>&1) || {
        echo "run_liggghts_percolate.sh: LIGGGHTS failed ($tag); last lines:" >&2; tail -20 "$WORK/out.$tag" >&2; exit 1; }
      loop=$(awk '/^Loop time of/{t=$4} END{print t}' "$WORK/out.$tag")
      rate=$(awk -v s="$STEPS" -v t="$loop" 'BEGIN{printf "%.6e", 5000 * s / t}')
      LIGR[$R,$np]="${LIGR[$R,$np]:-} $rate"
      echo "LIGGGHTS R=$R np=$np rep $rep: loop $loop s, $rate fine-steps/s"
      if [ "$rep" = 1 ] && [ "$np" = 1 ] && [ -f "$DECKDIR/analyze.py" ]; then
        stats=$(python3 "$DECKDIR/analyze.py" fines "$WORK/bed.dump" "$WORK/fines_final_$tag.dump")
        PHYS[$R]=${stats%%$'\n'*}  # its first line (no pipe into head: with pipefail a closed pipe would end the script)
      fi
    done
    if [ -n "$BENCH" ]; then
      line=$("$BENCH" --R "$R" --threads 1,2 --time "$T" --reps 1 $BENCH_ARGS 2>/dev/null)
      read -r p1 p2 <<< "$(echo "$line" | python3 -c '
import json, sys
j = json.load(sys.stdin)
rate = {int(r["threads"]): r["fine_steps_per_second"] for r in j["results"]}
print(rate[1], rate[2])')"
      POR[$R,1]="${POR[$R,1]:-} $p1"
      POR[$R,2]="${POR[$R,2]:-} $p2"
      echo "poresift R=$R rep $rep: 1 thread $p1, 2 threads $p2 fine-steps/s"
      [ "$rep" = 1 ] && PHYS[poresift$R]=$(echo "$line" | python3 -c '
import json, sys
r = json.load(sys.stdin)["results"][0]
print("poresift: slow_in_bed(|v|<1mm/s)=%.4f mean_depth=%.3f D trapped(window)=%.4f passed=%.4f" % (r["slow_fraction"], r["mean_depth_over_D"], r["trapped_fraction"], r["passed_fraction"]))')
    fi
  done
done

echo
echo "=== medians of $REPS, T = $T s ($STEPS steps), 5000 fines"
summary="{\"benchmark\":\"percolate_vs_liggghts\",\"time_s\":$T,\"reps\":$REPS,\"results\":["
first=1
for R in $R_LIST; do
  for np in $NP_LIST; do
    l=$(echo ${LIGR[$R,$np]} | tr ' ' '\n' | median)
    line="R=$R: LIGGGHTS np=$np $l fine-steps/s ($(awk -v a="$l" -v n="$np" 'BEGIN{printf "%.4g", a / n}') per core)"
    entry="{\"R\":$R,\"cores\":$np,\"liggghts\":$l"
    if [ -n "$BENCH" ]; then
      p=$(echo ${POR[$R,$np]} | tr ' ' '\n' | median)
      ratio=$(awk -v a="$p" -v b="$l" 'BEGIN{printf "%.2f", a / b}')
      line="$line; poresift $np thread(s) $p ($(awk -v a="$p" -v n="$np" 'BEGIN{printf "%.4g", a / n}') per core): ratio $ratio"
      entry="$entry,\"poresift\":$p,\"ratio\":$ratio"
    fi
    echo "$line"
    [ $first = 1 ] || summary="$summary,"
    summary="$summary$entry}"
    first=0
  done
  echo "  physics at T (rep 1, np=1): ${PHYS[$R]:-}"
  [ -n "${PHYS[poresift$R]:-}" ] && echo "  ${PHYS[poresift$R]}"
done
echo "$summary]}"
