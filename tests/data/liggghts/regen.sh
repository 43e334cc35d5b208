#!/usr/bin/env bash
# Regenerates the LIGGGHTS test data of this folder with Debian 12's LIGGGHTS:
#   bed.in       -> bed.data, bed.dump  (1800 spheres poured and settled, on NP = 2 MPI ranks)
#   percolate.in -> fines_init_R6_np1.dump, fines_init_R7_np1.dump  (5000 fines inserted on 1 rank;
#                   T = 0: only the insertion is needed, the deck's run of 0 steps follows it)
# then checks the new files against SHA256SUMS (the files in git). Needs, as root:
#   apt-get install -y --no-install-recommends liggghts openmpi-bin
#
# Usage: tests/data/liggghts/regen.sh [OUT_DIR]
#   OUT_DIR: where the four files go (default: a new temporary folder, printed at the end, so that
#   the files in git are not overwritten by accident; give this folder to replace them).
#   LIG (default: liggghts on PATH) and NP (default 2) may be set in the environment.
# A different LIGGGHTS build, MPI or rank count gives another (statistically equivalent) bed, which
# changes the exact numbers some tests check: keep NP = 2 for the bed.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LIG=${LIG:-$(command -v liggghts || true)}
NP=${NP:-2}
[ -n "$LIG" ] || { echo "regen.sh: liggghts not found; install it: apt-get install -y --no-install-recommends liggghts openmpi-bin" >&2; exit 1; }
OUT=${1:-$(mktemp -d)}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$HERE/bed.in" "$HERE/percolate.in" "$WORK/"
cd "$WORK"
run() {  # run LOGNAME cmd...: the screen output to LOGNAME.out, shown if the command fails
  local name=$1; shift
  echo "regen.sh: $*"
  "$@" > "$name.out" 2>&1 || { echo "regen.sh: $name failed; last lines:" >&2; tail -25 "$name.out" >&2; exit 1; }
}
mpi=()
[ "$NP" -gt 1 ] && mpi=(mpirun --allow-run-as-root --oversubscribe -np "$NP")
# 1. the bed (about 25 s on 2 cores): pour, settle in 0.05 s chunks until KE < 1e-8 J, write it out.
run bed "${mpi[@]}" "$LIG" -in bed.in -var out bed -log log.bed -echo none -nocite
# 2. the fines of bench_percolate: LIGGGHTS's insertion on one process, for R = 6 and 7.
for R in 6 7; do
  run "fines_R$R" "$LIG" -in percolate.in -var R "$R" -var N 5000 -var T 0 -var skinf 1.0 -var seed 49979687 \
      -var tag "R${R}_np1" -var odir . -log "log.fines_R$R" -echo none -nocite
done
cp bed.data bed.dump fines_init_R6_np1.dump fines_init_R7_np1.dump "$OUT/"
echo "regen.sh: wrote bed.data bed.dump fines_init_R6_np1.dump fines_init_R7_np1.dump to $OUT"
cd "$OUT"
if sha256sum --quiet -c "$HERE/SHA256SUMS"; then
  echo "regen.sh: identical to the files in git"
else
  echo "regen.sh: differs from the files in git (another build or rank count?); see README.md before replacing them" >&2
  exit 3
fi
