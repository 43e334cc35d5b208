"""The command line's machine-readable contract (issue: Foundation). Standard library only.
Usage: test_cli.py PATH_TO_PORESIFT"""
import json
import os
import tempfile
import unittest

import cli_common
from cli_common import run, run_json, start




class Threshold(unittest.TestCase):
    def test_half_width(self):
        j = run_json("threshold", "--w", "0.1")
        for key in ("w", "Rt0", "SSS", "LLL", "SLL", "SSL"):
            self.assertIn(key, j)
        self.assertEqual(j["w"], 0.1)
        self.assertAlmostEqual(j["Rt0"], 6.4641016, places=6)
        self.assertAlmostEqual(j["SSS"], 6.4641016151377 / 0.9, places=9)
        self.assertAlmostEqual(j["LLL"], 6.4641016151377 / 1.1, places=9)
        self.assertTrue(j["LLL"] < j["SLL"] < j["SSL"] < j["SSS"])

    def test_overlap(self):
        j = run_json("threshold", "--overlap", "0.02")
        self.assertEqual(set(["overlap", "Rt", "sealed"]) - set(j), set())
        self.assertAlmostEqual(j["Rt"], 3 ** 0.5 / ((2 - 3 ** 0.5) - 0.04), places=10)
        self.assertFalse(j["sealed"])
        j = run_json("threshold", "--overlap", "0.2")
        self.assertTrue(j["sealed"])
        self.assertIsNone(j["Rt"])

    def test_force(self):
        j = run_json("threshold", "--force", "6", "--youngs", "1e10", "--poisson", "0.3", "--diameter", "0.004")
        self.assertIn("overlap", j)
        self.assertAlmostEqual(j["Rt"], 6.57, places=2)
        e_star = 1e10 / (2 * (1 - 0.09))
        self.assertAlmostEqual(j["overlap"], (1.5 * 6 / (e_star * 0.004 ** 2)) ** (2 / 3), places=12)

    def test_target(self):
        j = run_json("threshold", "--target-rt", "7", "--youngs", "1e9")
        self.assertAlmostEqual(j["overlap_limit"], 0.5 * ((2 - 3 ** 0.5) - 3 ** 0.5 / 7), places=12)
        self.assertGreater(j["force_limit"], 0)

    def test_general_triad(self):
        j = run_json("threshold", "--radii", "0.45,0.55,0.55", "--diameter", "1")
        self.assertAlmostEqual(j["Rt"], run_json("threshold", "--w", "0.1")["SLL"], places=10)

    def test_paper_table(self):
        j = run_json("threshold")
        self.assertGreater(len(j["comparisons"]), 10)
        code, out, _ = run("threshold")
        self.assertEqual(code, 0)
        self.assertIn("7.1823", out)


class Throat(unittest.TestCase):
    def test_equilateral(self):
        h = 3 ** 0.5
        j = run_json("throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1", "--sphere", f"1,{h!r},0,1")
        self.assertEqual(j["status"], "open")
        self.assertAlmostEqual(j["radius"], 2 / 3 ** 0.5 - 1, places=14)
        self.assertEqual(len(j["center"]), 3)
        self.assertAlmostEqual(j["center"][1], 1 / 3 ** 0.5, places=14)
        self.assertTrue(j["inside"])

    def test_sealed_and_degenerate(self):
        j = run_json("throat", "--sphere", "0,0,0,1", "--sphere", "1.5,0,0,1", "--sphere", "0.75,1.299,0,1")
        self.assertEqual(j["status"], "sealed")
        self.assertEqual(j["radius"], 0)
        j = run_json("throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1", "--sphere", "4,0,0,1")
        self.assertEqual(j["status"], "degenerate")

    def test_readable(self):
        code, out, _ = run("throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1", "--sphere", "1,2,0,1")
        self.assertEqual(code, 0)
        self.assertIn("status", out)


class BadInput(unittest.TestCase):
    CASES = [
        ("threshold", "--w", "1.0"),
        ("threshold", "--w", "-0.1"),
        ("threshold", "--w", "nan"),
        ("threshold", "--w"),
        ("threshold", "--w", "abc"),
        ("threshold", "--overlap", "inf"),
        ("threshold", "--force", "6", "--youngs", "-1e9"),
        ("threshold", "--force", "6", "--youngs", "1e9", "--poisson", "0.5"),
        ("threshold", "--force", "6", "--youngs", "1e9", "--poisson", "-1"),
        ("threshold", "--force", "6"),
        ("threshold", "--force", "-6", "--youngs", "1e9"),
        ("threshold", "--overlap", "0.01", "--force", "6", "--youngs", "1e9"),
        ("threshold", "--radii", "1,2"),
        ("threshold", "--radii", "1,-2,3"),
        ("threshold", "--bogus"),
        ("throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1"),
        ("throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1", "--sphere", "1,2,0,-1"),
        ("throat", "--sphere", "0,0,0,1", "--sphere", "2,0,0,1", "--sphere", "1,2,nan,1"),
        ("throat", "--sphere", "0,0,0", "--sphere", "2,0,0,1", "--sphere", "1,2,0,1"),
        ("nosuchcommand",),
        (),
    ]

    def test_exit_status_two_with_one_line_message(self):
        for args in self.CASES:
            with self.subTest(args=args):
                code, out, err = run(*args)
                self.assertEqual(code, 2, f"{args}: exit {code}, stderr {err!r}")
                lines = [ln for ln in err.splitlines() if ln.strip()]
                self.assertEqual(len(lines), 1, f"{args}: {err!r}")
                self.assertIn("error", lines[0])

    def test_message_says_what_is_allowed(self):
        _, _, err = run("threshold", "--w", "1.5")
        self.assertIn("[0, 1)", err)
        _, _, err = run("threshold", "--force", "1", "--youngs", "1e9", "--poisson", "0.7")
        self.assertIn("(-1, 0.5)", err)

    def test_help(self):
        for args in (("--help",), ("threshold", "--help"), ("throat", "--help"), ("figure", "--help"),
                     ("figure", "thresholds", "--help")):
            with self.subTest(args=args):
                code, out, _ = run(*args)
                self.assertEqual(code, 0)
                self.assertIn("Usage", out)


def fcc_bed(path, cells=3, layers=6, spacing_factor=1.0, extra_header="", bad_line=None):
    """An FCC crystal of touching spheres (D = 1 mm), periodic in x and y, bounded in z."""
    D = 1e-3
    a = D * 2 ** 0.5 * spacing_factor  # conventional cubic cell edge
    basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
    rows, n = [], 0
    for i in range(cells):
        for j in range(cells):
            for k in range(layers):
                for b in basis:
                    n += 1
                    x, y, z = ((i + b[0]) * a, (j + b[1]) * a, (k + b[2]) * a + D / 2)
                    rows.append(f"{n},1,{x!r},{y!r},{z!r},{D / 2!r}")
    if bad_line is not None:
        rows[bad_line[0]] = bad_line[1]
    with open(path, "w") as f:
        f.write("# poresift bed v1\n")
        f.write(f"# box_lo: 0 0 0\n# box_hi: {cells * a!r} {cells * a!r} {layers * a + D!r}\n# periodic: xy\n")
        f.write(extra_header)
        f.write("id,type,x,y,z,r\n" + "\n".join(rows) + "\n")
    return n


class Throats(unittest.TestCase):
    def test_contract_and_fcc_threshold(self):
        with tempfile.TemporaryDirectory() as d:
            bed = os.path.join(d, "fcc.csv")
            n = fcc_bed(bed)
            j = run_json("throats", bed, "--R", "6,7", "--exclude-bottom", "1", "--exclude-top", "1")
            for key in ("n_spheres", "n_throats", "packing_fraction", "mean_overlap", "passing_probability", "Pp_at"):
                self.assertIn(key, j)
            self.assertEqual(j["n_spheres"], n)
            self.assertGreater(j["n_throats"], 100)
            self.assertEqual(len(j["passing_probability"]["R"]), len(j["passing_probability"]["Pp"]))
            # The narrowest FCC throats are the contact triads: every fine with R > 6.4641 passes.
            self.assertAlmostEqual(j["full_passage_R"], 3 ** 0.5 / (2 - 3 ** 0.5), places=9)
            self.assertEqual(j["Pp_at"]["7"], 1.0)
            self.assertLess(j["Pp_at"]["6"], 1.0)
            self.assertAlmostEqual(j["mean_overlap"], 0.0, places=9)

    def test_out_directory(self):
        with tempfile.TemporaryDirectory() as d:
            bed = os.path.join(d, "fcc.csv")
            fcc_bed(bed)
            out = os.path.join(d, "out")
            code, _, err = run("throats", bed, "--out", out, "--exclude-bottom", "1", "--exclude-top", "1")
            self.assertEqual(code, 0, err)
            for name in ("throats.csv", "passing_probability.csv", "passing_probability.png", "throat_size_cdf.csv",
                         "overlap_pdf.csv", "overlap_pdf.png", "bed.vtp", "throats.vtp", "summary.json"):
                self.assertGreater(os.path.getsize(os.path.join(out, name)), 0, name)
            with open(os.path.join(out, "throats.csv")) as f:
                header = [ln for ln in f if not ln.startswith("#")][0].strip().split(",")
            self.assertIn("R_throat", header)

    def test_bad_files(self):
        with tempfile.TemporaryDirectory() as d:
            cases = {
                "negative_radius": dict(bad_line=(5, "6,1,0.001,0.001,0.002,-0.0005")),
                "non_numeric": dict(bad_line=(7, "8,1,0.001,abc,0.002,0.0005")),
                "nan": dict(bad_line=(7, "8,1,0.001,nan,0.002,0.0005")),
                "missing_field": dict(bad_line=(9, "10,1,0.001,0.002,0.0005")),
                "outside_box": dict(bad_line=(9, "10,1,0.001,0.001,5.0,0.0005")),
            }
            for name, kw in cases.items():
                with self.subTest(case=name):
                    bed = os.path.join(d, name + ".csv")
                    fcc_bed(bed, **kw)
                    out = os.path.join(d, "out_" + name)
                    code, _, err = run("throats", bed, "--out", out)
                    self.assertEqual(code, 2, err)
                    self.assertIn(name + ".csv:", err)  # file:line
                    self.assertRegex(err, r"\.csv:\d+:")
                    self.assertFalse(os.path.exists(out), "no output for a refused bed")
            code, _, err = run("throats", os.path.join(d, "no_such_file.csv"))
            self.assertEqual(code, 2)
            code, _, err = run("throats", bed, "--tessellation", "voronoi")
            self.assertEqual(code, 2)


class Figures(unittest.TestCase):
    def test_thresholds_csv_and_png(self):
        with tempfile.TemporaryDirectory() as d:
            code, out, err = run("figure", "thresholds", "--out", d)
            self.assertEqual(code, 0, err)
            for name in ("fig02_rt_vs_w", "fig08_rt_vs_overlap", "fig09_rt_vs_force"):
                self.assertGreater(os.path.getsize(os.path.join(d, name + ".csv")), 100)
                with open(os.path.join(d, name + ".png"), "rb") as f:
                    self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertEqual([n for n in os.listdir(d) if "partial" in n], [])
            with open(os.path.join(d, "fig02_rt_vs_w.csv")) as f:
                rows = [ln.split(",") for ln in f if not ln.startswith("#")]
            header, data = rows[0], rows[1:]
            w = [float(r[header.index("w")]) for r in data]
            sss = [float(r[header.index("SSS")]) for r in data]
            for wi, si in zip(w, sss):
                self.assertAlmostEqual(si, (3 ** 0.5 / (2 - 3 ** 0.5)) / (1 - wi), places=10)

    def test_out_is_a_file(self):
        with tempfile.NamedTemporaryFile() as f:
            code, _, err = run("figure", "thresholds", "--out", f.name)
            self.assertEqual(code, 2, err)

TINY_SCENE = """[simulation]
dt = 5e-6
steps = 300
gravity = [0, 0, -9.81]
skin = 0.001
[box]
lo = [0, 0, 0]
hi = [0.03, 0.03, 0.06]
periodic = "xy"
[materials.paper]
youngs_modulus = 5e7
poisson_ratio = 0.4
restitution = 0.8
friction = 0.5
density = 2500
[[walls]]
axis = "z"
side = "lo"
position = 0.0
material = "paper"
[[particles.lattice]]
lo = [0, 0, 0.0]
hi = [0.03, 0.03, 0.0185]
spacing = 0.006
radius = 0.0025
jitter = 0.5
material = "paper"
[output]
timeseries_every = 50
vtk_every = 100
track = [0, 74]
"""


class Dem(unittest.TestCase):
    def scene(self, d, text=TINY_SCENE):
        path = os.path.join(d, "scene.toml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_contract_and_outputs(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "out")
            j = run_json("dem", self.scene(d), "--out", out, "--threads", "2")
            for key in ("steps", "simulated_time", "wall_time", "particle_steps_per_second", "kinetic_energy", "contacts",
                        "mean_overlap", "max_overlap", "particles"):
                self.assertIn(key, j)
            self.assertEqual(j["particles"], 75)  # 5 x 5 x 3 lattice sites
            self.assertEqual(j["steps"], 300)
            self.assertAlmostEqual(j["simulated_time"], 300 * 5e-6, places=12)
            self.assertGreater(j["kinetic_energy"], 0)
            for name in ("timeseries.csv", "final.csv", "summary.json", "snapshot_000000.vtp", "snapshot_000100.vtp",
                         "snapshot_000300.vtp"):
                self.assertGreater(os.path.getsize(os.path.join(out, name)), 0, name)
            with open(os.path.join(out, "timeseries.csv")) as f:
                rows = [ln.strip().split(",") for ln in f if not ln.startswith("#")]
            self.assertIn("kinetic_energy_j", rows[0])
            self.assertIn("wall0_pressure_pa", rows[0])
            self.assertEqual([r[0] for r in rows[1:]], [str(s) for s in range(0, 301, 50)])
            with open(os.path.join(out, "final.csv")) as f:
                self.assertEqual(f.readline().strip(), "# poresift bed v1")
            # Tracked particles: 7 output steps x 2 particles; the top one falls under gravity.
            with open(os.path.join(out, "tracks.csv")) as f:
                rows = [ln.strip().split(",") for ln in f if not ln.startswith("#")]
            self.assertEqual(rows[0][:3], ["step", "time_s", "particle"])
            self.assertEqual(len(rows) - 1, 14)
            top = [r for r in rows[1:] if r[2] == "74"]
            self.assertLess(float(top[-1][rows[0].index("vz_m_s")]), 0.0)
            self.assertAlmostEqual(float(top[-1][rows[0].index("fz_n")]),
                                   -9.81 * 2500 * 4 / 3 * 3.141592653589793 * 0.0025 ** 3, delta=1e-9)
            # Steps override and thread count: the same physics bit for bit.
            out1 = os.path.join(d, "out1")
            j1 = run_json("dem", self.scene(d), "--out", out1, "--threads", "1")
            with open(os.path.join(out, "final.csv")) as a, open(os.path.join(out1, "final.csv")) as b:
                self.assertEqual(a.read(), b.read())
            self.assertEqual(j1["kinetic_energy"], j["kinetic_energy"])
            j2 = run_json("dem", self.scene(d), "--out", out1, "--steps", "20")
            self.assertEqual(j2["steps"], 20)

    def test_interrupt_and_resume(self):
        import signal
        import time
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "out")
            scene = self.scene(d, TINY_SCENE.replace("steps = 300", "steps = 100000000").replace("vtk_every = 100", "vtk_every = 0"))
            p = start("dem", scene, "--out", out, "--quiet")
            time.sleep(0.7)
            p.send_signal(signal.SIGTERM)
            _, err = p.communicate(timeout=30)
            self.assertEqual(p.returncode, 128 + signal.SIGTERM, err)
            self.assertIn("checkpoint", err)
            with open(os.path.join(out, "checkpoint.json")) as f:
                step = json.load(f)["step"]
            self.assertGreater(step, 0)
            j = run_json("dem", scene, "--out", out, "--resume", os.path.join(out, "checkpoint.json"), "--steps",
                         str(step + 40))
            self.assertEqual(j["steps"], 40)
            self.assertEqual(j["step"], step + 40)
            # Resumed = never interrupted, bit for bit (the checkpoint holds forces and springs).
            whole = os.path.join(d, "whole")
            run_json("dem", scene, "--out", whole, "--steps", str(step + 40))
            # The series files of the two parts, appended, are those of the whole run.
            for name in ("final.csv", "timeseries.csv", "tracks.csv"):
                with open(os.path.join(out, name)) as a, open(os.path.join(whole, name)) as b:
                    self.assertEqual(a.read(), b.read(), name)

    def test_bad_scene(self):
        with tempfile.TemporaryDirectory() as d:
            for bad, key in (("side = \"lo\"", "side = \"up\""), ("skin = 0.001", "skinn = 0.001"),
                             ("track = [0, 74]", "track = [0, 75]")):
                with self.subTest(edit=key):
                    out = os.path.join(d, "out")
                    code, _, err = run("dem", self.scene(d, TINY_SCENE.replace(bad, key)), "--out", out)
                    self.assertEqual(code, 2, err)
                    self.assertRegex(err, r"scene\.toml:\d+:")
                    self.assertEqual(len(err.strip().splitlines()), 1, err)
                    self.assertFalse(os.path.exists(out), "no output for a refused scene")
            code, _, err = run("dem", os.path.join(d, "no_such.toml"))
            self.assertEqual(code, 2, err)
            code, _, err = run("dem", self.scene(d), "--steps", "5", "--time", "1")
            self.assertEqual(code, 2, err)


if __name__ == "__main__":
    cli_common.take_executable()
    unittest.main(verbosity=1)
