"""The contract of `poresift bed` (issue: packed-bed generation). Standard library only.
Usage: test_bed_cli.py PATH_TO_PORESIFT PATH_TO_STUDIES_BEDS"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

EXE = None
BEDS = None

SUMMARY_KEYS = ("n_particles", "packing_fraction", "height", "mean_overlap", "max_overlap", "coordination",
                "stress", "wall_pressure", "protocol", "seed")


def run(*args, timeout=120):
    p = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def run_json(*args):
    code, out, err = run(*args, "--json")
    assert code == 0, f"exit {code}: {err}"
    lines = out.strip().splitlines()
    assert len(lines) == 1, f"expected one JSON line, got {out!r}"
    return json.loads(lines[0])


def recipe(name):
    return os.path.join(BEDS, name)


def box_hi_x(bed_csv):
    with open(bed_csv) as f:
        for line in f:
            if line.startswith("# box_hi:"):
                return float(line.split(":")[1].split()[0])
    raise AssertionError("no box_hi in " + bed_csv)


class BedCli(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="poresift_bed_cli_")
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def test_bad_recipe_names_file_and_line(self):
        bad = self.path("bad.toml")
        with open(bad, "w") as f:
            f.write('[bed]\nprotocol = "settling"\n\n[settling]\nsid = 20\n')
        code, out, err = run("bed", "--config", bad, "--out", self.path("o"))
        self.assertEqual(code, 2, err)
        self.assertIn("bad.toml:5:", err)
        self.assertIn("settling.sid", err)
        self.assertEqual(out, "")
        # A value out of range, and a recipe that is not TOML at all.
        with open(bad, "w") as f:
            f.write('[bed]\nprotocol = "compression"\n[material]\nyoungs_modulus = -1\n')
        code, _, err = run("bed", "--config", bad, "--out", self.path("o"))
        self.assertEqual(code, 2)
        self.assertIn("bad.toml:4:", err)
        with open(bad, "w") as f:
            f.write("[bed\n")
        code, _, err = run("bed", "--config", bad, "--out", self.path("o"))
        self.assertEqual(code, 2)
        self.assertIn("bad.toml:1:", err)

    def test_usage_errors(self):
        code, _, err = run("bed", "--config", self.path("missing.toml"))
        self.assertEqual(code, 2)
        self.assertIn("no such file", err)
        code, _, _ = run("bed")  # --config is required
        self.assertEqual(code, 2)
        code, _, _ = run("bed", "--config", recipe("settled-w0.toml"), "--particles", "0")
        self.assertEqual(code, 2)
        code, _, err = run("bed", "--config", recipe("settled-w0.toml"), "--resume", self.path("nothing.json"))
        self.assertEqual(code, 2)
        self.assertIn("--resume", err)

    def test_settled_bed_json_files_and_scaling(self):
        out = self.path("w0")
        j = run_json("bed", "--config", recipe("settled-w0.toml"), "--particles", "300", "--out", out, "--quiet")
        for key in SUMMARY_KEYS:
            self.assertIn(key, j)
        self.assertEqual(j["n_particles"], 300)
        self.assertEqual(j["seed"], 1)
        self.assertIsNone(j["wall_pressure"])
        self.assertIsInstance(j["protocol"], str)
        self.assertEqual(len(j["stress"]), 3)
        self.assertTrue(all(len(row) == 3 for row in j["stress"]))
        self.assertGreater(j["stress"][2][2], 0.0)
        self.assertLess(j["mean_overlap"], 1e-3)
        self.assertLess(j["max_overlap"], 1e-3)
        self.assertGreater(j["packing_fraction"], 0.55)
        self.assertLess(j["packing_fraction"], 0.66)
        self.assertGreater(j["height"], 3.0)
        for name in ("bed.csv", "bed.vtp", "summary.json", "overlap_pdf.csv"):
            self.assertTrue(os.path.isfile(os.path.join(out, name)), name)
        with open(os.path.join(out, "summary.json")) as f:
            self.assertEqual(json.load(f), j)
        # --particles keeps the aspect ratio: the side is 20 D (300 / 15000)^(1/3).
        self.assertAlmostEqual(box_hi_x(os.path.join(out, "bed.csv")), 20 * 0.005 * (300 / 15000) ** (1 / 3), places=9)
        # The bed file is what `poresift throats` reads.
        t = run_json("throats", os.path.join(out, "bed.csv"), "--no-plot")
        self.assertEqual(t["n_spheres"], 300)

    def test_compressed_bed_matches_the_servo(self):
        j = run_json("bed", "--config", recipe("ls-E1e9-P1e3.toml"), "--particles", "300", "--out", self.path("ls"))
        for key in SUMMARY_KEYS:
            self.assertIn(key, j)
        self.assertEqual(j["n_particles"], 300)
        self.assertAlmostEqual(j["wall_pressure"], 1e3, delta=1.0)
        self.assertAlmostEqual(j["stress"][2][2], 1e3, delta=30.0)
        self.assertEqual(j["pressure"], 1e3)
        self.assertAlmostEqual(j["E_over_P"], 1e6)
        # Force balance with Hertz: ~1e-4, far below the paper's 0.65 %.
        self.assertLess(j["mean_overlap"], 1.05 * j["force_balance_overlap_trace"])
        self.assertLess(j["mean_overlap"], 1e-3)

    def test_seed_fixes_the_bed(self):
        def bed(seed, out):
            code, _, err = run("bed", "--config", recipe("settled-w0.toml"), "--particles", "250", "--seed", str(seed),
                               "--out", self.path(out), "--quiet")
            self.assertEqual(code, 0, err)
            with open(self.path(out, "bed.csv")) as f:
                return f.read()

        a, b, c = bed(3, "a"), bed(3, "b"), bed(4, "c")
        self.assertEqual(a, b)
        self.assertNotEqual(a, c)

    def test_interrupt_then_resume_gives_the_same_bed(self):
        base = ["bed", "--config", recipe("settled-w0.toml"), "--quiet", "--threads", "1"]
        args = base + ["--particles", "600"]
        code, _, err = run(*args, "--out", self.path("whole"))
        self.assertEqual(code, 0, err)
        out = self.path("cut")
        p = subprocess.Popen([EXE, *args, "--out", out], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        if p.returncode == 0:
            self.skipTest("the run finished within 1 s; nothing to interrupt")
        self.assertEqual(p.returncode, 128 + signal.SIGINT, err)
        self.assertIn("--resume", err)
        checkpoint = os.path.join(out, "checkpoint.json")
        self.assertTrue(os.path.isfile(checkpoint))
        j = run_json(*args, "--out", out, "--resume", checkpoint)
        self.assertTrue(j["resumed"])
        self.assertEqual(j["n_particles"], 600)
        with open(os.path.join(out, "bed.csv")) as f, open(self.path("whole", "bed.csv")) as g:
            self.assertEqual(f.read(), g.read())
        # The checkpoint fixes --particles.
        code, _, err = run(*base, "--particles", "500", "--out", out, "--resume", checkpoint)
        self.assertEqual(code, 2)
        self.assertIn("differs from the checkpoint", err)


if __name__ == "__main__":
    EXE = os.path.abspath(sys.argv.pop(1))
    BEDS = os.path.abspath(sys.argv.pop(1))
    unittest.main()
