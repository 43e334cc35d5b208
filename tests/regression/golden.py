"""The golden set: every command of the CLI run on small inputs, its JSON and files recorded, so that
a change to the layers below the CLI (drivers moved into the library, writers moved into io/) can
be shown to keep every output bit for bit.

Usage:
  golden.py PORESIFT check    run every case into a temporary folder, compare with tests/regression/golden/
  golden.py PORESIFT write    regenerate tests/regression/golden/ (after a deliberate change; name it
                              in the commit, with the reason)
  golden.py PORESIFT check --case NAME   one case only (a regex over the case names)

What is compared: standard output of --json commands (as JSON), and every file a case writes,
byte for byte, except
  - PNG figures (matplotlib's bytes change with its version): every case runs with --no-plot;
  - numbers that measure the machine, not the physics (wall times, steps per second), in JSON
    and in the report, which are replaced by "<machine>" before the comparison (VOLATILE_KEYS);
  - the temporary folder's path, replaced by "<tmp>", and the source tree's, by "<src>".
Standard library only."""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
GOLDEN = os.path.join(HERE, "golden")
INPUTS = os.path.join(HERE, "inputs")
SOURCE = os.path.dirname(os.path.dirname(HERE))

# JSON keys whose values measure the machine (time, speed), not the result.
VOLATILE_KEYS = {"wall_time", "wall_s", "fine_steps_per_second", "steps_per_second", "elapsed_s", "seconds",
                 "stepping_s", "particle_steps_per_second", "wall_time_s", "cpu_s", "time_s_wall", "build_s", "throughput"}
# Phrases of the report that measure the machine: its wall time, its threads, a section's time.
VOLATILE_PHRASES = [
    (re.compile(r"Wall time [0-9.]+ ?(s|min)"), "Wall time <machine>"),
    (re.compile(r"\d+ hardware threads?; \d+ jobs? at a time, \d+ threads? each"), "<machine>"),
    (re.compile(r"\| [0-9.]+ s \|$", re.MULTILINE), "| <machine> |"),
]


def scrub_json(value):
    if isinstance(value, dict):
        return {k: ("<machine>" if k in VOLATILE_KEYS else scrub_json(v)) for k, v in value.items()}
    if isinstance(value, list):
        return [scrub_json(v) for v in value]
    return value


def normalise_text(text, tmp):
    for path, name in ((os.path.realpath(tmp), "<tmp>"), (tmp, "<tmp>"), (SOURCE, "<src>")):
        text = text.replace(path, name)
    return text


def normalise_file(path, tmp):
    """A file's comparable form: JSON re-dumped without the machine's numbers, text with <tmp>."""
    with open(path, "rb") as f:
        raw = f.read()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw
    text = normalise_text(text, tmp)
    if path.endswith(".json"):
        try:
            return (json.dumps(scrub_json(json.loads(text)), indent=1, sort_keys=True) + "\n").encode()
        except json.JSONDecodeError:
            pass
    if path.endswith((".md", ".html")):
        for pattern, replacement in VOLATILE_PHRASES:
            text = pattern.sub(replacement, text)
    return text.encode()


def normalise_stdout(stdout, tmp):
    stdout = normalise_text(stdout, tmp)
    try:
        return (json.dumps(scrub_json(json.loads(stdout)), indent=1, sort_keys=True) + "\n").encode()
    except json.JSONDecodeError:
        return stdout.encode()


def cases(tmp):
    """(name, argv, output folder or None). Inputs are files in the repository only."""
    bed_small = os.path.join(SOURCE, "tests", "data", "bed_small.csv")
    lattice = os.path.join(INPUTS, "lattice_bed.csv")
    settled = os.path.join(INPUTS, "settled_w0.2_400.csv")
    beds = os.path.join(SOURCE, "studies", "beds")
    out = lambda name: os.path.join(tmp, name)
    return [
        ("threshold", ["threshold", "--json"], None),
        ("threshold-w", ["threshold", "--w", "0.1", "--json"], None),
        ("threshold-overlap", ["threshold", "--overlap", "0.02", "--json"], None),
        ("threshold-force", ["threshold", "--force", "6", "--youngs", "1e10", "--poisson", "0.3", "--diameter", "0.004",
                             "--json"], None),
        ("threshold-w-force", ["threshold", "--w", "0.2", "--force", "6", "--youngs", "1e9", "--json"], None),
        ("threshold-target", ["threshold", "--target-rt", "7", "--youngs", "1e9", "--json"], None),
        ("threshold-triad", ["threshold", "--radii", "0.002,0.0025,0.003", "--overlaps", "0,1e-5,0", "--diameter",
                             "0.005", "--json"], None),
        ("throat", ["throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1", "--sphere", "1,1.7320508,0,1", "--json"],
         None),
        ("throats", ["throats", settled, "--R", "6,7,8", "--json", "--no-plot", "--quiet", "--out", out("throats")],
         out("throats")),
        ("throats-plain", ["throats", bed_small, "--tessellation", "delaunay", "--exclude-bottom", "0", "--exclude-top",
                           "0", "--json", "--quiet"], None),
        ("figure-thresholds", ["figure", "thresholds", "--no-plot", "--out", out("figure")], out("figure")),
        ("dem", ["dem", os.path.join(INPUTS, "scene.toml"), "--threads", "2", "--json", "--quiet",
                 "--out", out("dem")], out("dem")),
        ("percolate", ["percolate", "--bed", lattice, "--R", "7", "--fines", "150", "--time", "0.06", "--threads", "2",
                       "--no-plot", "--seed", "5", "--json", "--quiet", "--out", out("percolate")], out("percolate")),
        ("percolate-trap", ["percolate", "--bed", lattice, "--R", "4", "--fines", "60", "--time", "0.05", "--threads", "1",
                            "--floor", "wall", "--scheme", "standard", "--snapshots", "0.02", "--no-plot", "--seed", "2",
                            "--json", "--quiet", "--out", out("percolate-trap")], out("percolate-trap")),
        ("bed-settled", ["bed", "--config", os.path.join(beds, "settled-w0.toml"), "--particles", "300", "--threads", "2",
                         "--json", "--quiet", "--out", out("bed-settled")], out("bed-settled")),
        ("bed-ls", ["bed", "--config", os.path.join(beds, "ls-E1e9-P1e3.toml"), "--particles", "300", "--threads", "2",
                    "--json", "--quiet", "--out", out("bed-ls")], out("bed-ls")),
        ("reproduce-quick", ["reproduce", "--quick", "--no-plot", "--json", "--quiet", "--out", out("reproduce")],
         out("reproduce")),
    ]


# Files of a case that are not results: the reproduce cache (its entries' own outputs are compared
# through the report's numbers) and logs of child processes.
def compared_files(folder):
    found = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith("cache"))
        for f in sorted(files):
            if f.endswith((".png", ".log")) or f.startswith("checkpoint"):
                continue
            found.append(os.path.relpath(os.path.join(root, f), folder))
    return found


def run_case(exe, name, argv, folder, tmp):
    p = subprocess.run([exe, *argv], capture_output=True, text=True, timeout=900, cwd=tmp)
    if p.returncode != 0:
        raise RuntimeError(f"{name}: exit {p.returncode}: {p.stderr.strip()[-2000:]}")
    outputs = {"stdout": normalise_stdout(p.stdout, tmp)}
    if folder:
        for rel in compared_files(folder):
            outputs[os.path.join("files", rel)] = normalise_file(os.path.join(folder, rel), tmp)
    return outputs


def main():
    if len(sys.argv) < 3 or sys.argv[2] not in ("check", "write"):
        print(__doc__)
        return 2
    exe, mode = os.path.abspath(sys.argv[1]), sys.argv[2]
    only = re.compile(sys.argv[sys.argv.index("--case") + 1]) if "--case" in sys.argv else None
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, argv, folder in cases(tmp):
            if only and not only.search(name):
                continue
            outputs = run_case(exe, name, argv, folder, tmp)
            golden = os.path.join(GOLDEN, name)
            if mode == "write":
                shutil.rmtree(golden, ignore_errors=True)
                for rel, data in outputs.items():
                    os.makedirs(os.path.dirname(os.path.join(golden, rel)), exist_ok=True)
                    with open(os.path.join(golden, rel), "wb") as f:
                        f.write(data)
                print(f"wrote {name}: {len(outputs)} outputs")
                continue
            recorded = set()
            for root, _, files in os.walk(golden):
                recorded |= {os.path.relpath(os.path.join(root, f), golden) for f in files}
            if not recorded:
                failures.append(f"{name}: no golden outputs recorded under {golden}")
                continue
            for rel in sorted(recorded - outputs.keys()):
                failures.append(f"{name}: {rel} is recorded but was not written")
            for rel in sorted(outputs.keys() - recorded):
                failures.append(f"{name}: {rel} was written but is not recorded")
            for rel in sorted(recorded & outputs.keys()):
                with open(os.path.join(golden, rel), "rb") as f:
                    want = f.read()
                if want != outputs[rel]:
                    failures.append(f"{name}: {rel} differs from the golden copy{first_difference(want, outputs[rel])}")
            print(f"{name}: {len(recorded)} outputs compared")
    for f in failures:
        print("FAIL", f)
    if mode == "check":
        print(f"golden: {len(failures)} difference(s)")
    return 1 if failures else 0


def first_difference(want, got):
    a, b = want.decode(errors="replace").split("\n"), got.decode(errors="replace").split("\n")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f" (line {i + 1}: recorded {x[:160]!r}, now {y[:160]!r})"
    return f" (recorded {len(a)} lines, now {len(b)})"


if __name__ == "__main__":
    sys.exit(main())
