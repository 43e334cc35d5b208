#!/usr/bin/python3
"""Before/after of one benchmark across builds, interleaved: each round runs every build once, in
the order given, so that a load that changes during the measurement hits them alike.

  bench/compare_builds.py ROUNDS LABEL=BINARY [LABEL=BINARY ...] -- BENCHMARK ARGUMENTS

Prints, per result name of the benchmark's one-line JSON, each build's median of the rounds of its
*_per_second value, its ratio to the first build, and the range of the rounds. Standard library only.
"""
import json
import statistics
import subprocess
import sys


def rate(result):
    for key in ("particle_steps_per_second", "fine_steps_per_second"):
        if key in result:
            return result[key]
    return next((v for k, v in result.items() if k.endswith("per_second")), None)


def main(argv):
    if "--" not in argv or len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    cut = argv.index("--")
    rounds = int(argv[1])
    builds = [a.split("=", 1) for a in argv[2:cut]]
    args = argv[cut + 1:]
    values = {}
    for r in range(rounds):
        for label, binary in builds:
            out = subprocess.run([binary] + args, capture_output=True, text=True, check=True).stdout
            for result in json.loads(out.strip().splitlines()[-1]).get("results", []):
                values.setdefault(result["name"], {}).setdefault(label, []).append(rate(result))
        print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    for name, per_build in values.items():
        first = statistics.median(per_build[builds[0][0]])
        cells = []
        for label, _ in builds:
            v = per_build[label]
            m = statistics.median(v)
            cells.append(f"{label} {m:.4g} (x{m / first:.3f}) [{min(v):.3g}..{max(v):.3g}]")
        print(f"{name}: " + ", ".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
