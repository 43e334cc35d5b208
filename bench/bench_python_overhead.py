#!/usr/bin/env python3
"""What the Python package costs over the C++ library it calls (issue: under 5 %).

Two problems, each timed both ways in the same process, taking turns, --reps times:
  throats      the throat study of the 16,200-sphere benchmark bed (tests/data/liggghts/bed.dump
               tiled 3 x 3, as bench_throats does): poresift.throats(bed) with its summary and a
               P_p, and again with all twelve columns made into arrays (162,558 throats), against
               study::ThroatStudyRun built and run from C++ alone (_poresift._cpp_throat_study_wall,
               timed in C++).
  percolate    a 1 s run of --fines fines at R = 7 through the LIGGGHTS bed: poresift.percolate()
               with its arrays, against percolation::PercolationRun from C++ alone.
Prints one line of JSON: per problem the medians, min and max of both, wall and CPU time (of the
process, all threads: the steadier on a shared machine), and the overheads (python median / C++
median - 1).

    PYTHONPATH=build/release/python /usr/bin/python3 bench/bench_python_overhead.py [--reps 5] [--fines 2000]
"""
import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import poresift
from poresift import _poresift

ROOT = Path(__file__).resolve().parents[1]


def tiled(bed, n):
    """The bed tiled n x n in x and y (it is periodic there, so the tiles join)."""
    lo, hi = bed.box
    L = hi - lo
    shifts = [(i * L[0], j * L[1], 0.0) for i in range(n) for j in range(n)]
    centers = np.concatenate([bed.centers + s for s in shifts])
    radii = np.tile(bed.radii, n * n)
    box = [lo, [lo[0] + n * L[0], lo[1] + n * L[1], hi[2]]]
    return poresift.Bed(centers, radii, box, periodic=bed.periodic, reference_diameter=bed.reference_diameter)


def summary(samples):
    return {"median_s": statistics.median(samples), "min_s": min(samples), "max_s": max(samples), "n": len(samples)}


def measure(name, python_call, cpp_call, reps):
    """Wall and CPU time (of the process: all threads) of both, taking turns; the overhead of each."""
    py, py_cpu, cpp, cpp_cpu = [], [], [], []
    python_call()  # warm: page in the bed, the allocator
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        python_call()
        py.append(time.perf_counter() - t0)
        py_cpu.append(time.process_time() - c0)
        wall, cpu = cpp_call()
        cpp.append(wall)
        cpp_cpu.append(cpu)
    p, c, pc, cc = summary(py), summary(cpp), summary(py_cpu), summary(cpp_cpu)
    return {"name": name, "python": p, "cpp": c, "python_cpu": pc, "cpp_cpu": cc,
            "overhead": p["median_s"] / c["median_s"] - 1.0, "overhead_cpu": pc["median_s"] / cc["median_s"] - 1.0}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--fines", type=int, default=2000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--bed", default=str(ROOT / "tests" / "data" / "liggghts" / "bed.dump"))
    a = ap.parse_args()
    source = poresift.read_bed(a.bed)
    big = tiled(source, 3)

    def throats_python():
        t = poresift.throats(big, progress=False)
        return t.summary, t.passing_probability(7.0)

    def throats_python_all_columns():
        t = poresift.throats(big, progress=False)
        return t.summary, dict(t.columns)

    def percolate_python():
        r = poresift.percolate(source, R=7, fines=a.fines, time=1.0, seed=1, threads=a.threads, progress=False)
        return r.fines, r.series

    results = [
        measure("throats_16200", throats_python, lambda: _poresift._cpp_throat_study_wall(big), a.reps),
        measure("throats_16200_with_all_columns", throats_python_all_columns,
                lambda: _poresift._cpp_throat_study_wall(big), a.reps),
        measure(f"percolate_1s_{a.fines}_fines", percolate_python,
                lambda: _poresift._cpp_percolation_wall(source, 7.0, a.fines, 1.0, 1, a.threads), a.reps),
    ]
    print(json.dumps({"benchmark": "python_overhead", "spheres": len(big), "results": results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
