"""What the CLI test scripts share: the poresift executable under test, running it, and reading
its one-line --json output. Each script sets cli_common.EXE from its first argument."""
import json
import os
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
