"""poresift under MPI (`mpirun -np N --oversubscribe`): `percolate` spread over ranks equals the
one-process run bit for bit (every CSV, every number of summary.json but the wall time and what
names the ranks and threads), whatever the ranks and threads; a stop under 3 ranks resumes under
2 to the same result; commands that do not spread are refused; `reproduce --quick` spread over 2
ranks writes the report of the one-process run; `reproduce --dry-run` lists what would run.
Usage: test_mpi_cli.py PATH_TO_PORESIFT PATH_TO_MPIRUN"""
import filecmp
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import cli_common
from cli_common import lattice_bed, run, run_json

MPIRUN = None
HERE = os.path.dirname(os.path.abspath(__file__))
BED = os.path.join(HERE, "..", "data", "liggghts", "bed.dump")  # 1800 spheres, 10D x 10D, periodic in x and y
# CI runs as root, which Open MPI refuses unless told; the suite's ranks share two cores.
# In containers the shared-memory transport's single-copy path (CMA, ptrace) is often forbidden: off.
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_btl="self,vader",
           OMPI_MCA_btl_vader_single_copy_mechanism="none")
# Numbers that say how it ran, not what it computed.
HOW_IT_RAN = {"wall_time", "fine_steps_per_second", "out", "ranks", "threads", "resumed_from_step"}


def mpirun(ranks, *args, timeout=600):
    p = subprocess.run([MPIRUN, "-np", str(ranks), "--oversubscribe", cli_common.EXE, *args], capture_output=True,
                       text=True, timeout=timeout, env=ENV)
    return p.returncode, p.stdout, p.stderr


def read_json(path):
    with open(path) as f:
        return json.load(f)


def same_files(test, a, b):
    names = sorted(f for f in os.listdir(a) if f.endswith(".csv"))
    test.assertGreater(len(names), 3)
    for name in names:
        test.assertTrue(filecmp.cmp(os.path.join(a, name), os.path.join(b, name), shallow=False), name)
    ja, jb = (read_json(os.path.join(d, "summary.json")) for d in (a, b))
    test.assertEqual({k: v for k, v in ja.items() if k not in HOW_IT_RAN},
                     {k: v for k, v in jb.items() if k not in HOW_IT_RAN})
    return ja, jb


# Fines of a size distribution: each fine's release stream is its own.
FINES = ["--bed", BED, "--R", "6", "--fines", "10000", "--fine-distribution", "uniform", "--fine-width", "0.1",
         "--no-plot", "--quiet", "--json"]


class Percolate(unittest.TestCase):
    def test_ranks_and_threads_give_the_one_process_bits(self):
        with tempfile.TemporaryDirectory() as d:
            # Four lattice layers that small fines pass, reentering at the top: fine i's re-releases
            # draw from its own stream too, whichever rank holds it.
            bed = lattice_bed(os.path.join(d, "bed.csv"), n=8, layers=4)
            args = ["--bed", bed, "--R", "14", "--dt", "2e-6", "--fines", "2000", "--floor", "reenter",
                    "--fine-distribution", "uniform", "--fine-width", "0.1", "--time", "0.3", "--no-plot", "--quiet"]
            one = os.path.join(d, "one")
            j1 = run_json("percolate", *args, "--out", one, "--threads", "2")
            self.assertEqual(j1["ranks"], 1)
            for ranks, threads in ((2, 1), (3, 2)):
                out = os.path.join(d, f"np{ranks}")
                code, stdout, err = mpirun(ranks, "percolate", *args, "--json", "--out", out, "--threads", str(threads))
                self.assertEqual(code, 0, err)
                lines = stdout.strip().splitlines()
                self.assertEqual(len(lines), 1, "rank 0 alone prints")
                j = json.loads(lines[0])
                self.assertEqual(j["ranks"], ranks)
                self.assertEqual(j["engine"], j1["engine"])  # the shares' work counters sum to the whole's
                a, b = same_files(self, one, out)
                self.assertGreater(a["passed_fraction"], 0.02)  # fines did reach the floor and reenter

    def test_stopped_under_three_ranks_resumes_under_two(self):
        with tempfile.TemporaryDirectory() as d:
            whole, parts = os.path.join(d, "whole"), os.path.join(d, "parts")
            run_json("percolate", *FINES[:-1], "--time", "2.0", "--out", whole, "--threads", "1")
            p = subprocess.Popen([MPIRUN, "-np", "3", "--oversubscribe", cli_common.EXE, "percolate", *FINES,
                                  "--time", "2.0", "--out", parts, "--threads", "1"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
            checkpoint = os.path.join(parts, "checkpoint.json")
            time.sleep(4.0)  # well past the ranks' start, well before the end (~10 s)
            p.send_signal(signal.SIGTERM)  # mpirun passes it on to every rank
            p.communicate(timeout=120)
            self.assertTrue(os.path.exists(checkpoint), "the stopped run wrote its checkpoint")
            step = read_json(checkpoint)["step"]
            self.assertGreater(step, 0)
            self.assertLess(step, 400000)
            code, out, err = mpirun(2, "percolate", *FINES, "--time", "2.0", "--out", parts, "--threads", "1",
                                    "--resume", checkpoint)
            self.assertEqual(code, 0, err)
            self.assertEqual(json.loads(out)["resumed_from_step"], step)
            same_files(self, whole, parts)


class Refusals(unittest.TestCase):
    def test_a_command_that_does_not_spread(self):
        code, out, err = mpirun(2, "throats", BED)
        self.assertNotEqual(code, 0)
        self.assertIn("does not run over MPI", err)
        self.assertIn("only percolate and reproduce", err)

    def test_fewer_fines_than_ranks(self):
        with tempfile.TemporaryDirectory() as d:
            code, out, err = mpirun(3, "percolate", "--bed", BED, "--R", "7", "--fines", "2", "--time", "0.01",
                                    "--out", os.path.join(d, "o"), "--no-plot")
            self.assertNotEqual(code, 0)
            self.assertIn("2 fines cannot be spread over 3 ranks", err)


def report_without_timings(path):
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in ("wall_time_s", "machine")}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x
    with open(path) as f:
        return strip(json.load(f))


class Reproduce(unittest.TestCase):
    def test_quick_over_two_ranks_writes_the_one_process_report(self):
        with tempfile.TemporaryDirectory() as d:
            one, two = os.path.join(d, "one"), os.path.join(d, "two")
            dry = run_json("reproduce", "--quick", "--dry-run", "--out", two)
            self.assertEqual(dry["to_run"], len(dry["cases"]))
            self.assertFalse(os.path.exists(two), "a dry run writes nothing")
            fines = [c for c in dry["cases"] if c["kind"] == "fines"]
            self.assertTrue(fines and all(c["after"] for c in fines), "every fines run waits for its bed")
            self.assertGreater(dry["estimate_core_s"], dry["longest_chain_s"])
            code, out, err = mpirun(2, "reproduce", "--quick", "--no-plot", "--out", two, "--json", timeout=1200)
            self.assertEqual(code, 0, err)
            self.assertEqual(len(out.strip().splitlines()), 1, "rank 0 alone prints")
            self.assertIn("on rank 1", err, "rank 1 ran cases")
            run_json("reproduce", "--quick", "--no-plot", "--out", one, timeout=1200)
            self.assertEqual(report_without_timings(os.path.join(one, "report.json")),
                             report_without_timings(os.path.join(two, "report.json")))
            again = run_json("reproduce", "--quick", "--dry-run", "--out", two)
            self.assertEqual(again["to_run"], 0)
            self.assertEqual(again["estimate_core_s"], 0)


if __name__ == "__main__":
    cli_common.take_executable()
    MPIRUN = sys.argv.pop(1)
    unittest.main(verbosity=2)
