"""`poresift percolate`: its machine-readable contract, outputs, thread independence, interruption
and resumption, and refusal of bad input (exit status 2, one line). Standard library only.
Usage: test_percolate_cli.py PATH_TO_PORESIFT"""
import json
import os
import random
import signal
import tempfile
import time
import unittest

import cli_common
from cli_common import lattice_bed, run, run_json, start




def read(path):
    with open(path) as f:
        return f.read()


class Contract(unittest.TestCase):
    def test_json_and_outputs(self):
        with tempfile.TemporaryDirectory() as d:
            bed = lattice_bed(os.path.join(d, "bed.csv"))
            out = os.path.join(d, "out")
            j = run_json("percolate", "--bed", bed, "--R", "7", "--fines", "150", "--time", "0.06", "--out", out,
                         "--threads", "2", "--no-plot", "--seed", "5")
            for key in ("R", "n_fines", "time", "trapped_fraction", "passed_fraction", "mean_depth",
                        "fine_steps_per_second", "depth_distribution", "mean_percolation_velocity", "engine",
                        "time_step", "slow_fraction"):
                self.assertIn(key, j)
            self.assertEqual(j["R"], 7)
            self.assertEqual(j["n_fines"], 150)
            self.assertAlmostEqual(j["time"], 0.06, places=12)
            self.assertEqual(j["steps"], 12000)
            self.assertTrue(0 <= j["trapped_fraction"] <= 1 and 0 <= j["passed_fraction"] <= 1)
            self.assertGreater(j["fine_steps_per_second"], 0)
            self.assertGreater(j["engine"]["pair_evaluations"], 0, "the fines reached the bed")
            for name in ("summary.json", "timeseries.csv", "snapshot_t0.0600.csv", "depth_t0.0600.csv",
                         "fines_t0.0600.vtp", "bed.vtp", "exits.csv"):
                self.assertGreater(os.path.getsize(os.path.join(out, name)), 0, name)
            with open(os.path.join(out, "summary.json")) as f:
                self.assertEqual(json.load(f)["n_fines"], 150)
            # The .vtp series as one ParaView collection, in time order.
            pvd = read(os.path.join(out, "fines.pvd"))
            self.assertIn('<DataSet timestep="0.06" file="fines_t0.0600.vtp"/>', pvd)
            rows = [ln.split(",") for ln in read(os.path.join(out, "timeseries.csv")).splitlines() if not ln.startswith("#")]
            self.assertEqual(rows[0][:3], ["time_s", "trapped_fraction", "passed_fraction"])
            self.assertEqual(len(rows) - 1, 13)  # t = 0, 0.005, ..., 0.06
            # One thread: the same trajectories, bit for bit.
            out1 = os.path.join(d, "out1")
            run_json("percolate", "--bed", bed, "--R", "7", "--fines", "150", "--time", "0.06", "--out", out1,
                     "--threads", "1", "--no-plot", "--no-vtk", "--seed", "5")
            self.assertEqual(read(os.path.join(out, "snapshot_t0.0600.csv")), read(os.path.join(out1, "snapshot_t0.0600.csv")))
            # Another seed: other fines.
            out2 = os.path.join(d, "out2")
            run_json("percolate", "--bed", bed, "--R", "7", "--fines", "150", "--time", "0.06", "--out", out2,
                     "--no-plot", "--no-vtk", "--seed", "6")
            self.assertNotEqual(read(os.path.join(out, "snapshot_t0.0600.csv")), read(os.path.join(out2, "snapshot_t0.0600.csv")))

    def test_figures_and_readable_output(self):
        with tempfile.TemporaryDirectory() as d:
            bed = lattice_bed(os.path.join(d, "bed.csv"))
            out = os.path.join(d, "out")
            code, text, err = run("percolate", "--bed", bed, "--R", "8", "--fines", "80", "--time", "0.04", "--out", out,
                                  "--snapshots", "0.02", "--floor", "wall", "--fine-distribution", "uniform",
                                  "--fine-width", "0.1")
            self.assertEqual(code, 0, err)
            self.assertIn("trapped", text)
            for name in ("snapshot_t0.0200.png", "snapshot_t0.0400.png", "trapping.png"):
                self.assertGreater(os.path.getsize(os.path.join(out, name)), 1000, name)


class Materials(unittest.TestCase):
    def test_bed_material_reaches_the_summary_and_the_checkpoint(self):
        with tempfile.TemporaryDirectory() as d:
            bed = lattice_bed(os.path.join(d, "bed.csv"))
            common = ["percolate", "--bed", bed, "--R", "7", "--fines", "40", "--no-plot", "--no-vtk", "--quiet"]
            out = os.path.join(d, "out")
            j = run_json(*common, "--time", "0.03", "--out", out, "--bed-youngs", "1e9", "--bed-poisson", "0.3")
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
            for m in (j["materials"], summary["materials"]):
                self.assertEqual(m["bed"]["youngs_modulus"], 1e9)
                self.assertEqual(m["bed"]["poisson_ratio"], 0.3)
                self.assertEqual(m["fines"]["youngs_modulus"], 5e7)
                self.assertEqual(m["fines"]["poisson_ratio"], 0.4)
                for side in ("fines", "bed"):  # the rest is the fines' (the paper's) on both sides
                    self.assertEqual((m[side]["restitution"], m[side]["friction"], m[side]["density"]), (0.8, 0.5, 2500))
            # Without the options: one material, the fines', on both sides (today's runs).
            plain = run_json(*common, "--time", "0.03", "--out", os.path.join(d, "plain"))
            self.assertEqual(plain["materials"]["bed"], plain["materials"]["fines"])
            # The stiffer bed's pair is stiffer: a shorter Hertz contact, fewer steps per contact.
            self.assertLess(j["time_step"]["steps_per_contact_at_1m_s"], plain["time_step"]["steps_per_contact_at_1m_s"])
            self.assertNotEqual(j["engine"]["pair_evaluations"], 0)
            # A checkpoint of one bed material is refused by a run of another, naming the key.
            long = ["percolate", "--bed", bed, "--R", "6.5", "--fines", "200", "--time", "60", "--no-plot", "--no-vtk",
                    "--quiet", "--out", out, "--bed-poisson", "0.3"]  # trapped fines: it runs until stopped
            p = start(*long, "--bed-youngs", "1e9")
            time.sleep(1.5)
            p.send_signal(signal.SIGTERM)
            _, err = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 128 + signal.SIGTERM, err)
            code, _, err = run(*long, "--bed-youngs", "1e10", "--resume", os.path.join(out, "checkpoint.json"))
            self.assertEqual(code, 2, err)
            self.assertIn("materials", err)

    def test_bad_bed_material_exits_two_naming_the_option_and_the_range(self):
        with tempfile.TemporaryDirectory() as d:
            bed = lattice_bed(os.path.join(d, "bed.csv"))
            out = os.path.join(d, "out")
            for args, needles in [(("--bed-poisson", "0.7"), ("--bed-poisson", "[0, 0.5)")),
                                  (("--bed-poisson", "-0.1"), ("--bed-poisson", "[0, 0.5)")),
                                  (("--bed-poisson", "0.5"), ("--bed-poisson", "[0, 0.5)")),
                                  (("--bed-youngs", "0"), ("--bed-youngs", "positive")),
                                  (("--bed-youngs", "inf"), ("--bed-youngs", "> 0"))]:
                with self.subTest(args=args):
                    code, _, err = run("percolate", "--bed", bed, "--R", "7", *args, "--out", out, "--no-plot")
                    self.assertEqual(code, 2, err)
                    self.assertEqual(len(err.strip().splitlines()), 1, err)
                    for needle in needles:
                        self.assertIn(needle, err)
            self.assertFalse(os.path.exists(out))


class Resume(unittest.TestCase):
    def test_interrupt_and_resume_bit_for_bit(self):
        with tempfile.TemporaryDirectory() as d:
            bed = lattice_bed(os.path.join(d, "bed.csv"))
            out = os.path.join(d, "out")
            common = ["percolate", "--bed", bed, "--R", "6.5", "--fines", "200", "--no-plot", "--no-vtk", "--quiet",
                      "--sample-interval", "0.001"]
            p = start(*common, "--time", "60", "--out", out)
            time.sleep(1.5)
            p.send_signal(signal.SIGTERM)
            _, err = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 128 + signal.SIGTERM, err)
            self.assertIn("checkpoint", err)
            with open(os.path.join(out, "checkpoint.json")) as f:
                step = json.load(f)["step"]
            self.assertGreater(step, 0)
            end = (step + 2000) * 5e-6
            j = run_json(*common, "--time", repr(end), "--out", out, "--resume", os.path.join(out, "checkpoint.json"),
                         "--snapshots", repr(end))
            self.assertEqual(j["resumed_from_step"], step)
            self.assertEqual(j["steps"], step + 2000)
            ref = os.path.join(d, "ref")
            run_json(*common, "--time", repr(end), "--out", ref, "--snapshots", repr(end))
            tag = "%.4f" % end
            self.assertEqual(read(os.path.join(out, f"snapshot_t{tag}.csv")), read(os.path.join(ref, f"snapshot_t{tag}.csv")))
            ts_a = [ln for ln in read(os.path.join(out, "timeseries.csv")).splitlines() if not ln.startswith("#")]
            ts_b = [ln for ln in read(os.path.join(ref, "timeseries.csv")).splitlines() if not ln.startswith("#")]
            self.assertEqual(ts_a, ts_b)
            # A checkpoint belongs to its run: another R is refused.
            code, _, err = run("percolate", "--bed", bed, "--R", "7", "--fines", "200", "--time", repr(end), "--out", out,
                               "--resume", os.path.join(out, "checkpoint.json"), "--no-plot")
            self.assertEqual(code, 2, err)
            self.assertIn("R", err)


class BadInput(unittest.TestCase):
    def test_exit_status_two_with_one_line_message(self):
        with tempfile.TemporaryDirectory() as d:
            bed = lattice_bed(os.path.join(d, "bed.csv"))
            closed = lattice_bed(os.path.join(d, "closed.csv"), periodic="none")
            out = os.path.join(d, "out")
            cases = [
                ((), "--bed"),
                (("--bed", os.path.join(d, "missing.csv"), "--R", "7"), "no such file"),
                (("--bed", bed), "--R"),
                (("--bed", bed, "--R", "0.5"), "--R"),
                (("--bed", bed, "--R", "nan"), "--R"),
                (("--bed", bed, "--R", "7", "--fines", "0"), "--fines"),
                (("--bed", bed, "--R", "7", "--time", "-1"), "--time"),
                (("--bed", bed, "--R", "7", "--floor", "sideways"), "--floor"),
                (("--bed", bed, "--R", "7", "--scheme", "magic"), "--scheme"),
                (("--bed", bed, "--R", "7", "--dt", "1e-4"), "Rayleigh"),
                (("--bed", bed, "--R", "7", "--time", "0.1", "--snapshots", "0.5"), "--snapshots"),
                (("--bed", bed, "--R", "7", "--fine-distribution", "uniform"), "--fine-width"),
                (("--bed", bed, "--R", "7", "--fine-distribution", "bimodal", "--fine-width", "0.1"), "--fine-distribution"),
                (("--bed", closed, "--R", "7"), "periodic"),
                (("--bed", bed, "--R", "7", "--resume", os.path.join(d, "none.json")), "--resume"),
                (("--bed", bed, "--fines-from", bed, "--fines", "10"), "--fines-from"),
                (("--bed", bed, "--R", "7", "--bogus"), "bogus"),
            ]
            for args, needle in cases:
                with self.subTest(args=args):
                    code, _, err = run("percolate", *args, "--out", out, "--no-plot")
                    self.assertEqual(code, 2, f"{args}: {err}")
                    self.assertEqual(len(err.strip().splitlines()), 1, err)
                    self.assertIn(needle, err)
                    self.assertNotIn("Traceback", err)
            self.assertFalse(os.path.exists(out), "no output directory for refused input")

    def test_help(self):
        code, out, _ = run("percolate", "--help")
        self.assertEqual(code, 0)
        for word in ("--bed", "--R", "--fines", "--time", "--seed", "--out", "--json", "--resume"):
            self.assertIn(word, out)


if __name__ == "__main__":
    cli_common.take_executable()
    unittest.main(verbosity=1)
