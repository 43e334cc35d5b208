"""`poresift bed --export-lammps`: the deck it writes, run by LAMMPS, builds a bed statistically
equivalent to poresift's own of the same recipe, and its dump goes straight into `poresift throats`
and `poresift percolate`. Standard library only.
Usage: test_bed_lammps_cli.py PATH_TO_PORESIFT PATH_TO_TESTS_DATA_LAMMPS PATH_TO_STUDIES_BEDS
Needs LAMMPS's lmp (Debian's lammps, installed by scripts/install-deps.sh); without it the test
fails, it does not skip."""
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import cli_common
from cli_common import run, run_json

DATA = None
BEDS = None
LMP = shutil.which("lmp") or ("/usr/bin/lmp" if os.access("/usr/bin/lmp", os.X_OK) else None)
PARTICLES = "1000"
SEEDS = ("1", "2")

# Two engines integrate the same model with different summation orders, neighbour lists and
# Coulomb rules, so their trajectories part after a few collisions: the beds are independent
# realisations of the recipe, not copies. Each tolerance is therefore 3 sigma of the difference
# of two 2-bed means, sigma the seed-to-seed standard deviation of poresift's beds of this recipe
# at 1000 spheres (12 seeds, 2026-12-25): phi 0.0016, coordination 0.035, P_p(6) 0.0052,
# P_p(7) 0.0025; a difference of two means of 2 has standard deviation sigma sqrt(1/2 + 1/2).
# (LAMMPS's beds of seeds 1-4 scatter alike: 0.0009, 0.034, 0.0051, 0.0017.) A false alarm is a
# 0.3 % event per quantity. What it catches: a wrong stiffness or damping map shifts the
# overlaps and contacts; running poresift's FIRE stage instead of damped dynamics lowers the
# coordination by 0.08 (docs/beds.md), near this resolution, which is why the recipe has none.
TOLERANCE = {"packing_fraction": 0.005, "coordination": 0.11, "Pp6": 0.016, "Pp7": 0.008}


def tsuji_alpha(e):
    return 1.2728 - 4.2783 * e + 11.087 * e**2 - 22.348 * e**3 + 27.467 * e**4 - 18.022 * e**5 + 4.8218 * e**6


def interpolate(xs, ys, x):
    for k in range(1, len(xs)):
        if xs[k] >= x:
            t = (x - xs[k - 1]) / (xs[k] - xs[k - 1])
            return ys[k - 1] + t * (ys[k] - ys[k - 1])
    raise AssertionError(f"R = {x} is beyond the passing curve (up to {xs[-1]})")


def bed_statistics(bed):
    t = run_json("throats", bed, "--no-plot")
    pp = t["passing_probability"]
    return {"packing_fraction": t["packing_fraction"], "coordination": t["coordination"],
            "Pp6": interpolate(pp["R"], pp["Pp"], 6.0), "Pp7": interpolate(pp["R"], pp["Pp"], 7.0),
            "n_spheres": t["n_spheres"]}


class BedLammps(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="poresift_bed_lammps_")
        self.dir = self.tmp.name
        self.recipe = os.path.join(DATA, "settled-w0.2-damped.toml")

    def tearDown(self):
        self.tmp.cleanup()

    def export(self, out, *extra):
        return run_json("bed", "--config", self.recipe, "--particles", PARTICLES, "--export-lammps", out, *extra)

    def test_usage_errors(self):
        code, _, err = run("bed", "--config", os.path.join(BEDS, "ls-E1e9-P1e3.toml"), "--export-lammps",
                           os.path.join(self.dir, "ls"))
        self.assertEqual(code, 2)
        self.assertIn("only settling recipes", err)
        code, _, err = run("bed", "--config", self.recipe, "--export-lammps", os.path.join(self.dir, "r"), "--resume",
                           os.path.join(self.dir, "checkpoint.json"))
        self.assertEqual(code, 2)
        self.assertIn("--resume", err)

    def test_deck_files_and_contact_map(self):
        out = os.path.join(self.dir, "deck")
        j = self.export(out)
        self.assertEqual(j["deck"], os.path.join(out, "in.bed"))
        self.assertEqual(j["data"], os.path.join(out, "bed.data"))
        self.assertEqual(j["dump"], os.path.join(out, "bed.dump"))
        self.assertEqual(j["n_particles"], 1000)
        self.assertTrue(os.path.isfile(j["deck"]) and os.path.isfile(j["data"]))
        self.assertFalse(os.path.exists(j["dump"]), "nothing is run: LAMMPS writes the dump")
        with open(j["data"]) as f:
            data = f.read()
        self.assertIn("\n1000 atoms\n", data)
        # The data file is the release lattice: poresift reads it as a bed (x, y periodic).
        code, _, err = run("throats", j["data"], "--periodic", "xy", "--no-plot", "--json")
        self.assertEqual(code, 0, err)
        with open(j["deck"]) as f:
            deck = f.read()
        coeffs = [line.split() for line in deck.splitlines() if line.startswith("pair_coeff")]
        self.assertEqual(len(coeffs), 2)  # the soft stage, then the stiff one
        for c, kn in zip(coeffs, (1e4, 2e5)):
            self.assertEqual(float(c[4]), kn)
            self.assertAlmostEqual(float(c[8]), 2.0 / 7.0 * kn, delta=1e-9 * kn)
            self.assertEqual(float(c[10]), 0.04)
            # poresift's dashpot -2 beta sqrt(k_n m*), e = 0.5, as LAMMPS's tsuji alpha(e') sqrt(m* k_n).
            beta = math.log(0.5) / math.sqrt(math.log(0.5) ** 2 + math.pi**2)
            self.assertAlmostEqual(tsuji_alpha(float(c[5])), -2.0 * beta, places=12)
        self.assertIn("fix             halt_1 all halt", deck)
        self.assertIn("write_dump      all custom bed.dump id type x y z radius", deck)

    def test_lammps_bed_matches_poresift_bed(self):
        self.assertIsNotNone(LMP, "lmp not found: install Debian's lammps (scripts/install-deps.sh); this test "
                                  "runs the deck of `poresift bed --export-lammps`")
        runs = []
        for seed in SEEDS:
            out = os.path.join(self.dir, "lammps-" + seed)
            self.export(out, "--seed", seed)
            log = open(os.path.join(out, "screen.txt"), "w")
            runs.append((out, log, subprocess.Popen([LMP, "-in", "in.bed", "-log", "log.lammps"], cwd=out, stdout=log,
                                                    stderr=subprocess.STDOUT)))
        for out, log, p in runs:
            code = p.wait(timeout=600)
            log.close()
            with open(os.path.join(out, "screen.txt")) as f:
                screen = f.read()
            self.assertEqual(code, 0, f"lmp failed in {out}:\n{screen[-3000:]}")
            self.assertIn("poresift: stage 2 static", screen)
        lammps, own = [], []
        for seed in SEEDS:
            dump = os.path.join(self.dir, "lammps-" + seed, "bed.dump")
            lammps.append(bed_statistics(dump))
            bed = os.path.join(self.dir, "poresift-" + seed)
            run_json("bed", "--config", self.recipe, "--particles", PARTICLES, "--seed", seed, "--out", bed, "--quiet",
                     timeout=300)
            own.append(bed_statistics(os.path.join(bed, "bed.csv")))
        report = []
        for key, tol in TOLERANCE.items():
            a = sum(s[key] for s in lammps) / len(lammps)
            b = sum(s[key] for s in own) / len(own)
            report.append(f"{key}: LAMMPS {a:.4f} poresift {b:.4f} (|diff| {abs(a - b):.4f}, tolerance {tol})")
        print("\n".join(report), file=sys.stderr)
        for s in lammps:
            self.assertEqual(s["n_spheres"], 1000)
        for key, tol in TOLERANCE.items():
            a = sum(s[key] for s in lammps) / len(lammps)
            b = sum(s[key] for s in own) / len(own)
            self.assertLess(abs(a - b), tol, "\n".join(report))
        # The dump is what percolate reads: x-y periodic, the floor below.
        dump = os.path.join(self.dir, "lammps-1", "bed.dump")
        p = run_json("percolate", "--bed", dump, "--R", "7", "--fines", "200", "--time", "0.3", "--no-plot", "--no-vtk",
                     "--quiet", "--out", os.path.join(self.dir, "percolate"), timeout=300)
        self.assertEqual(p["bed_spheres"], 1000)
        self.assertEqual(p["n_fines"], 200)


if __name__ == "__main__":
    cli_common.take_executable()
    DATA = os.path.abspath(sys.argv.pop(1))
    BEDS = os.path.abspath(sys.argv.pop(1))
    unittest.main(verbosity=2)
