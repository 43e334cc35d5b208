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

# The compression recipe (tests/data/lammps/ls-E1e9-P1e4-damped.toml, 1000 spheres): both engines
# compress the same LS packing (the data file is poresift's pre-compressed starting state) by
# ~1e-3 of strain, so a seed's two beds are one bed carried to rest by two engines, not two
# realisations: the test compares each seed's pair. Each tolerance is 4 times the RMS of the
# LAMMPS - poresift difference over seeds 1-8 (2026-12-25): phi 1.49e-5, mean delta/D 1.57e-6,
# coordination 0.0072, P_p(6) 2.9e-4, P_p(6.4) 1.3e-4 (P_p(7) is 1 in these beds; the passing
# curve rises from 0.84 at R = 6 to 0.996 at 6.5). For scale, the seed-to-seed standard deviation
# of poresift's beds (seeds 1-8): phi 0.0015, delta/D 1.0e-5 (of 5.8e-4), coordination 0.028,
# P_p(6) 0.0079, P_p(6.4) 0.0027, so every tolerance but the coordination's is a fraction of it: a
# bed not made from this packing fails. What it catches: delta/D ~ (P/E*)^(2/3), so a load or
# modulus off by 1.6 % moves the mean overlap by the tolerance.
COMPRESSION_TOLERANCE = {"packing_fraction": 6e-5, "mean_overlap": 6.3e-6, "coordination": 0.029, "Pp6": 0.0012,
                         "Pp6.4": 0.00052}


def tsuji_alpha(e):
    return 1.2728 - 4.2783 * e + 11.087 * e**2 - 22.348 * e**3 + 27.467 * e**4 - 18.022 * e**5 + 4.8218 * e**6


def interpolate(xs, ys, x):
    for k in range(1, len(xs)):
        if xs[k] >= x:
            t = (x - xs[k - 1]) / (xs[k] - xs[k - 1])
            return ys[k - 1] + t * (ys[k] - ys[k - 1])
    raise AssertionError(f"R = {x} is beyond the passing curve (up to {xs[-1]})")


def bed_statistics(bed, radii=(6.0, 7.0)):
    t = run_json("throats", bed, "--no-plot")
    pp = t["passing_probability"]
    s = {"packing_fraction": t["packing_fraction"], "coordination": t["coordination"],
         "mean_overlap": t["mean_overlap"], "n_spheres": t["n_spheres"]}
    for r in radii:
        s[f"Pp{r:g}"] = interpolate(pp["R"], pp["Pp"], r)
    return s


class BedLammps(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="poresift_bed_lammps_")
        self.dir = self.tmp.name
        self.recipe = os.path.join(DATA, "settled-w0.2-damped.toml")
        self.compression = os.path.join(DATA, "ls-E1e9-P1e4-damped.toml")

    def tearDown(self):
        self.tmp.cleanup()

    def export(self, out, *extra):
        return run_json("bed", "--config", self.recipe, "--particles", PARTICLES, "--export-lammps", out, *extra)

    def test_usage_errors(self):
        code, _, err = run("bed", "--config", os.path.join(BEDS, "ls-target-overlap-1pct.toml"), "--export-lammps",
                           os.path.join(self.dir, "ls"))
        self.assertEqual(code, 2)
        self.assertIn("target_mean_overlap needs poresift's pressure search", err)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "ls")), "nothing is written for a refused recipe")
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

    def test_compression_deck_and_contact_map(self):
        out = os.path.join(self.dir, "ls-deck")
        j = run_json("bed", "--config", self.compression, "--particles", PARTICLES, "--export-lammps", out)
        self.assertEqual(j["n_particles"], 1000)
        with open(j["data"]) as f:
            data = f.read()
        self.assertIn("\n1000 atoms\n1 atom types\n", data)  # the lid's point is created by the deck
        # The data file is poresift's own starting state: the LS packing (jammed: its contacts touch),
        # pre-compressed, so that it reads back as a bed whose contacts overlap.
        t = run_json("throats", j["data"], "--periodic", "xy", "--no-plot")
        self.assertEqual(t["n_spheres"], 1000)
        self.assertGreater(t["mean_overlap"], 1e-5)
        with open(j["deck"]) as f:
            deck = f.read()
        E, nu, e, mu = 1e9, 0.3, 0.8, 0.5
        e_star = E / (2 * (1 - nu * nu))
        g_star = E / (4 * (2 - nu) * (1 + nu))
        beta = math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi**2)
        pair = [line.split() for line in deck.splitlines() if line.startswith("pair_coeff")]
        self.assertEqual(len(pair), 1)
        walls = [line.split() for line in deck.splitlines() if "wall/gran" in line and line.startswith("fix")]
        self.assertEqual([w[3] for w in walls], ["wall/gran", "wall/gran/region"])  # the floor, the lid
        for c, modulus in [(pair[0][3:], E)] + [(w[5:], E / (1 + nu)) for w in walls]:
            self.assertEqual(c[0], "hertz/material")
            # LAMMPS's pairs take E* = E / (2 (1 - nu^2)) from E, its walls E' / (2 (1 - nu)).
            self.assertAlmostEqual(float(c[1]), modulus, delta=1e-12 * E)
            self.assertEqual(float(c[3]), nu)
            self.assertEqual(c[4:6], ["tangential", "mindlin"])
            self.assertAlmostEqual(float(c[6]), 8 * g_star, delta=1e-9 * g_star)
            # gamma_t / gamma_n = sqrt(S_t / S_n) = 2 sqrt(G*/E*); alpha(e') = -sqrt(5) beta.
            self.assertAlmostEqual(float(c[7]), 2 * math.sqrt(g_star / e_star), places=12)
            self.assertEqual(float(c[8]), mu)
            self.assertAlmostEqual(tsuji_alpha(float(c[2])), -math.sqrt(5) * beta, places=12)
            self.assertIn("damping tsuji limit_damping", " ".join(c))
        self.assertNotIn("fix             gravity", deck)
        self.assertIn("fix             lid_motion lid_atom move variable NULL NULL NULL NULL NULL v_lid_vz", deck)
        self.assertIn("write_dump      bed custom bed.dump", deck)

    def run_lammps(self, recipe, prefix, last_stage):
        """Exports `recipe` for each of SEEDS into DIR/PREFIX-SEED and runs the decks, two at a time."""
        self.assertIsNotNone(LMP, "lmp not found: install Debian's lammps (scripts/install-deps.sh); this test "
                                  "runs the deck of `poresift bed --export-lammps`")
        runs = []
        for seed in SEEDS:
            out = os.path.join(self.dir, prefix + seed)
            run_json("bed", "--config", recipe, "--particles", PARTICLES, "--seed", seed, "--export-lammps", out,
                     timeout=120)
            log = open(os.path.join(out, "screen.txt"), "w")
            runs.append((out, log, subprocess.Popen([LMP, "-in", "in.bed", "-log", "log.lammps"], cwd=out, stdout=log,
                                                    stderr=subprocess.STDOUT)))
        for out, log, p in runs:
            code = p.wait(timeout=600)
            log.close()
            with open(os.path.join(out, "screen.txt")) as f:
                screen = f.read()
            self.assertEqual(code, 0, f"lmp failed in {out}:\n{screen[-3000:]}")
            self.assertIn(f"poresift: stage {last_stage} static", screen)

    def check_packing_is_poresifts(self, deck_dir, packing_csv):
        """The exported data file holds the LS packing poresift's own run compressed: the same recipe
        with that run's packing.csv as its packing file exports the same atoms, digit for digit."""
        with open(self.compression) as f:
            recipe = f.read().replace('relaxation = "damped"', f'relaxation = "damped"\npacking = "{packing_csv}"')
        path = os.path.join(self.dir, "with-packing.toml")
        with open(path, "w") as f:
            f.write(recipe)
        out = os.path.join(self.dir, "with-packing")
        run_json("bed", "--config", path, "--particles", PARTICLES, "--seed", SEEDS[0], "--export-lammps", out)

        def atoms(d):
            with open(os.path.join(d, "bed.data")) as f:
                return f.read().split("Atoms # sphere")[1]
        self.assertEqual(atoms(out), atoms(deck_dir))

    def test_compressed_lammps_bed_matches_poresift_bed(self):
        self.run_lammps(self.compression, "ls-lammps-", 1)
        report, failures = [], []
        for seed in SEEDS:
            out = os.path.join(self.dir, "ls-lammps-" + seed)
            with open(os.path.join(out, "screen.txt")) as f:
                line = [l for l in f.read().splitlines() if l.startswith("poresift: stage 1 static")][0]
            lid = float(line.split("lid pressure ")[1].split()[0])
            self.assertLess(abs(lid / 1e4 - 1), 1e-3, line)  # the servo held P = 1e4 Pa
            lammps = bed_statistics(os.path.join(out, "bed.dump"), (6.0, 6.4))
            self.assertEqual(lammps["n_spheres"], 1000)  # the lid's point is not in the dump
            bed = os.path.join(self.dir, "ls-poresift-" + seed)
            run_json("bed", "--config", self.compression, "--particles", PARTICLES, "--seed", seed, "--out", bed,
                     "--quiet", timeout=300)
            own = bed_statistics(os.path.join(bed, "bed.csv"), (6.0, 6.4))
            if seed == SEEDS[0]:
                self.check_packing_is_poresifts(out, os.path.join(bed, "packing.csv"))
            for key, tol in COMPRESSION_TOLERANCE.items():
                d = lammps[key] - own[key]
                report.append(f"seed {seed} {key}: LAMMPS {lammps[key]:.6g} poresift {own[key]:.6g} (diff {d:+.3g}, "
                              f"tolerance {tol})")
                if not abs(d) < tol:
                    failures.append(report[-1])
        print("\n".join(report), file=sys.stderr)
        self.assertEqual(failures, [], "\n".join(report))

    def test_lammps_bed_matches_poresift_bed(self):
        self.run_lammps(self.recipe, "lammps-", 2)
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
