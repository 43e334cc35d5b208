"""The contract of `poresift bed` (issue: packed-bed generation). Standard library only.
Usage: test_bed_cli.py PATH_TO_PORESIFT PATH_TO_STUDIES_BEDS"""
import json
import os
import signal
import sys
import tempfile
import time
import unittest

import cli_common
from cli_common import run, run_json, start
BEDS = None

SUMMARY_KEYS = ("n_particles", "packing_fraction", "height", "mean_overlap", "max_overlap", "coordination",
                "stress", "wall_pressure", "protocol", "seed")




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

    def read(self, *parts):
        with open(self.path(*parts)) as f:
            return f.read()

    def interrupt(self, args, out, signo, after_s):
        """Starts `poresift *args --out out`, sends signo after after_s seconds; returns (code, stderr)."""
        p = start(*args, "--out", out)
        time.sleep(after_s)
        p.send_signal(signo)
        _, err = p.communicate(timeout=120)
        return p.returncode, err

    def check_interrupt_and_rerun(self, recipe_name, particles, signo, after_s):
        """An uninterrupted run with 2 threads; the same run with 1 thread interrupted by signo and
        then re-run with the very same command: the same bed.csv, byte for byte."""
        args = ["bed", "--config", recipe(recipe_name), "--quiet", "--particles", str(particles)]
        code, _, err = run(*args, "--threads", "2", "--out", self.path("whole"))
        self.assertEqual(code, 0, err)
        out = self.path("cut")
        one = args + ["--threads", "1"]
        code, err = self.interrupt(one, out, signo, after_s)
        # The run must still be going after after_s (it takes several times longer): an honest
        # interruption, not a skipped test.
        self.assertEqual(code, 128 + signo, err)
        self.assertIn("checkpoint written", err)
        self.assertTrue(os.path.isfile(os.path.join(out, "checkpoint.json")))
        self.assertFalse(os.path.exists(os.path.join(out, "bed.csv")))
        j = run_json(*one, "--out", out)  # the same command again
        self.assertTrue(j["resumed"])
        self.assertEqual(j["n_particles"], particles)
        self.assertEqual(self.read("cut", "bed.csv"), self.read("whole", "bed.csv"))
        # The finished run removed its checkpoint: a third run starts afresh (and gives the same bed).
        self.assertFalse(os.path.exists(os.path.join(out, "checkpoint.json")))
        j = run_json(*one, "--out", out)
        self.assertFalse(j["resumed"])
        self.assertEqual(self.read("cut", "bed.csv"), self.read("whole", "bed.csv"))
        return args

    def test_sigint_then_same_command_resumes_settling_same_bed_for_1_and_2_threads(self):
        args = self.check_interrupt_and_rerun("settled-w0.toml", 1200, signal.SIGINT, 1.5)
        # An explicit --resume is checked against the recipe and the flags.
        out = self.path("cut2")
        code, err = self.interrupt(args + ["--threads", "1"], out, signal.SIGINT, 1.5)
        self.assertEqual(code, 128 + signal.SIGINT, err)
        checkpoint = os.path.join(out, "checkpoint.json")
        code, _, err = run(*args[:-2], "--particles", "500", "--out", out, "--resume", checkpoint)
        self.assertEqual(code, 2)
        self.assertIn("differs from the checkpoint", err)
        code, _, err = run("bed", "--config", recipe("settled-w0.2.toml"), "--quiet", "--out", out)
        self.assertEqual(code, 2)
        self.assertIn("checkpoint of the recipe", err)

    def test_sigterm_then_same_command_resumes_compression_same_bed_for_1_and_2_threads(self):
        # Interrupted during the LS growth or the FIRE relaxation, whichever is running at 1 s.
        self.check_interrupt_and_rerun("ls-E1e9-P1e3.toml", 1500, signal.SIGTERM, 1.0)

if __name__ == "__main__":
    cli_common.take_executable()
    BEDS = os.path.abspath(sys.argv.pop(1))
    unittest.main()
