#!/usr/bin/env bash
# The LIGGGHTS peer of bench_bed's BM_PeerDeckBed: tests/data/liggghts/bed.in as it is
# (1800 spheres, D = 5 mm, 10D x 10D periodic in x and y, Hertz-Mindlin E = 5e7, e = 0.8,
# mu = 0.5, dt = 5e-6, settled in 0.05 s chunks until KE < 1e-8 J), on 1 and 2 MPI processes,
# REPS times each: the wall time to a settled bed (/usr/bin/time, start-up included) and the
# simulated time it took. With the bench_bed binary it then runs BM_PeerDeckBed (poresift's
# protocol on the same spheres, box and e, mu) in the same session.
#
# Usage: bench/run_liggghts_bed.sh [REPS=1] [BENCH_BED]
# Needs Debian's liggghts (apt-get install -y liggghts) and mpirun (Open MPI).
set -euo pipefail
REPS=${1:-1}
BENCH=${2:-${PORESIFT_BENCH_BED:-}}
HERE=$(cd "$(dirname "$0")" && pwd)
DECK=${LIGGGHTS_DECK:-$HERE/../tests/data/liggghts/bed.in}
LIG=${LIG:-$(command -v liggghts || true)}
[ -n "$LIG" ] || { echo "run_liggghts_bed.sh: liggghts not found; apt-get install -y liggghts" >&2; exit 1; }
[ -f "$DECK" ] || { echo "run_liggghts_bed.sh: no deck at $DECK" >&2; exit 1; }
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$DECK" "$WORK/bed.in"
median() { sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }
for np in 1 2; do
  walls=""
  for r in $(seq 1 "$REPS"); do
    pre=""
    [ "$np" -gt 1 ] && pre="mpirun --allow-run-as-root --oversubscribe -np $np"
    (cd "$WORK" && /usr/bin/time -f "%e" -o "time.np${np}_$r" $pre "$LIG" -in bed.in -var out "bed_np${np}_$r" \
        -log "log.np${np}_$r" -echo none -nocite > "out.np${np}_$r" 2>&1) || {
      echo "run_liggghts_bed.sh: LIGGGHTS failed (np=$np); last lines:" >&2; tail -20 "$WORK/out.np${np}_$r" >&2; exit 1; }
    walls="$walls $(cat "$WORK/time.np${np}_$r")"
    settled=$(awk '/^BED_SETTLED/{print $3}' "$WORK/out.np${np}_$r")
  done
  echo "LIGGGHTS np=$np: settled bed of 1800 spheres, wall time per rep [s]:$walls, median $(echo $walls | tr ' ' '\n' | median) s; settled at t = $settled s (last rep)"
done
if [ -n "$BENCH" ]; then
  echo "poresift: $("$BENCH" --benchmark_filter=PeerDeck --reps "$REPS")"
fi
