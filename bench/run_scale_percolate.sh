#!/usr/bin/env bash
# The scale case of issue 20: 10^6 fines (R = 7, the paper's material and time step) through a
# 198,000-sphere settled bed (the LIGGGHTS bed tiled 10 x 11, bench/tile_bed.py) for T s (default
# 1), on one machine (one process, all threads) and under `mpirun -np 2` (one thread per rank),
# with the wall time, the stepping speed and each process's peak resident memory (GNU time).
# Prints one line of JSON per run. Long: ~2x10^11 fine-steps a run at T = 1.
# Usage: bench/run_scale_percolate.sh [PORESIFT=build/release/apps/poresift/poresift] [T=1.0] [FINES=1000000]
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
PORESIFT=${1:-$HERE/../build/release/apps/poresift/poresift}
T=${2:-1.0}
FINES=${3:-1000000}
PY=/usr/bin/python3
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
$PY "$HERE/tile_bed.py" "$HERE/../tests/data/liggghts/bed.dump" 10 11 "$WORK/bed.csv"
ARGS=(percolate --bed "$WORK/bed.csv" --R 7 --fines "$FINES" --time "$T" --no-plot --no-vtk --quiet --json)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
summary() {  # $1: label, $2: the JSON line, then the time -v files
  local label=$1 json=$2; shift 2
  local rss
  rss=$(for f in "$@"; do awk -F: '/Maximum resident set size/ {printf "%.0f,", $2 / 1024}' "$f"; done)
  $PY -c "
import json, sys
j = json.loads(sys.argv[2])
print(json.dumps({'case': sys.argv[1], 'bed_spheres': j['bed_spheres'], 'n_fines': j['n_fines'], 'time': j['time'],
                  'ranks': j['ranks'], 'threads': j['threads'], 'stepping_wall_s': j['wall_time'],
                  'fine_steps_per_second': j['fine_steps_per_second'], 'trapped_fraction': j['trapped_fraction'],
                  'passed_fraction': j['passed_fraction'], 'process_wall_s': float(sys.argv[4]),
                  'peak_rss_mib_per_process': [int(x) for x in sys.argv[3].split(',') if x]}))" "$label" "$json" "$rss" "${WALL}"
}
t0=$(date +%s.%N)
J=$(/usr/bin/time -v -o "$WORK/one.time" "$PORESIFT" "${ARGS[@]}" --threads 2 --out "$WORK/one")
WALL=$(echo "$(date +%s.%N) - $t0" | bc)
summary "one process, 2 threads" "$J" "$WORK/one.time"
t0=$(date +%s.%N)
J=$(mpirun -np 2 --oversubscribe sh -c '/usr/bin/time -v -o "$0.$OMPI_COMM_WORLD_RANK" "$@"' "$WORK/np2.time" \
      "$PORESIFT" "${ARGS[@]}" --threads 1 --out "$WORK/np2")
WALL=$(echo "$(date +%s.%N) - $t0" | bc)
summary "mpirun -np 2, 1 thread each" "$J" "$WORK"/np2.time.*
cmp "$WORK/one/timeseries.csv" "$WORK/np2/timeseries.csv" && echo '{"same_timeseries": true}'
