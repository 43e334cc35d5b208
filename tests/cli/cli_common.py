"""What the CLI test scripts share: the poresift executable under test, running it, and reading
its one-line --json output. Each script sets cli_common.EXE from its first argument."""
import json
import os
import random
import subprocess
import sys

EXE = None


def take_executable():
    """The executable: the script's first argument (removed, so that unittest sees the rest)."""
    global EXE
    EXE = os.path.abspath(sys.argv.pop(1))
    return EXE


def run(*args, timeout=120):
    p = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def start(*args):
    """The command running in the background (for interrupt tests), output captured."""
    return subprocess.Popen([EXE, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def run_json(*args, timeout=120):
    code, out, err = run(*args, "--json", timeout=timeout)
    assert code == 0, f"exit {code}: {err}"
    lines = out.strip().splitlines()
    assert len(lines) == 1, f"expected one JSON line, got {out!r}"
    return json.loads(lines[0])


def lattice_bed(path, n=6, layers=3, periodic="xy", seed=3):
    """Three layers of touching 5 mm spheres on a jittered square lattice (alternate layers
    shifted by half a cell), periodic in x and y: a small stand-in for a settled bed."""
    D = 5e-3
    rng = random.Random(seed)
    rows, k = [], 0
    for layer in range(layers):
        off = 0.5 * D * (layer % 2)
        for j in range(n):
            for i in range(n):
                k += 1
                x = ((i + 0.5) * D + off + rng.uniform(-0.05, 0.05) * D) % (n * D)
                y = ((j + 0.5) * D + off + rng.uniform(-0.05, 0.05) * D) % (n * D)
                z = 0.5 * D + 0.75 * D * layer
                rows.append(f"{k},1,{x!r},{y!r},{z!r},{D / 2!r}")
    with open(path, "w") as f:
        f.write(f"# poresift bed v1\n# box_lo: 0 0 0\n# box_hi: {n * D!r} {n * D!r} 0.1\n# periodic: {periodic}\n")
        f.write("id,type,x,y,z,r\n" + "\n".join(rows) + "\n")
    return path
