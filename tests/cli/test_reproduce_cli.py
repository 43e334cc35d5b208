"""`poresift reproduce --quick`: the whole paper at reduced size, interrupted and resumed, cached on
a rerun; the report's files and totals, and the qualitative claims the quick run must confirm.
Standard library only. Usage: test_reproduce_cli.py PATH_TO_PORESIFT"""
import glob
import json
import os
import signal
import tempfile
import time
import unittest

import cli_common
from cli_common import run, start

# Claims the reduced-size run must confirm (the list): section id -> claim text.
REQUIRED_CLAIMS = {
    "fig02": "SLL and SSL lie between LLL and SSS (LLL <= SLL <= SSL <= SSS) at every w > 0",
    "fig03": "the trapped fraction falls as R rises (w = 0, 0.2, 0.3)",
    "fig04": "monodisperse bed: P_p(R = 6) < 1 = P_p(R = 7)",
    "fig12": "Hertz scaling: ten times the pressure gives 10^(2/3) times the overlap (log10 ratio 0.667 +- 0.1)",
}



class Reproduce(unittest.TestCase):
    def test_interrupt_resume_report_and_cache(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "rep")
            # Interrupted once enough cases are finished: exit 130, finished work kept.
            p = start("reproduce", "--quick", "--out", out, "--quiet")
            deadline = time.time() + 300
            while time.time() < deadline and p.poll() is None:
                if len(glob.glob(os.path.join(out, "cache-quick", "*", "complete"))) >= 4:
                    break
                time.sleep(0.2)
            self.assertIsNone(p.poll(), "reproduce ended before it could be interrupted")
            p.send_signal(signal.SIGTERM)
            _, err = p.communicate(timeout=120)
            self.assertEqual(p.returncode, 130, err)
            self.assertIn("the same command resumes", err)
            finished = len(glob.glob(os.path.join(out, "cache-quick", "*", "complete")))
            self.assertGreaterEqual(finished, 4)
            self.assertFalse(os.path.exists(os.path.join(out, "report.md")), "a report from half a run")

            # Resumed: the finished cases are reused, the rest run, the report is written.
            t0 = time.time()
            code, stdout, err = run("reproduce", "--quick", "--out", out, "--quiet", "--json", timeout=600)
            self.assertEqual(code, 0, err)
            j = json.loads(stdout.strip().splitlines()[-1])
            self.assertGreaterEqual(j["cases_cached"], finished)
            self.assertLess(j["cases_cached"], j["cases"])
            first_run_s = time.time() - t0
            with open(os.path.join(out, "report.json")) as f:
                rep = json.load(f)
            for key in ("numbers_agree", "numbers_differ", "claims_hold", "claims_fail", "checks_hold", "checks_fail"):
                self.assertEqual(rep["totals"][key], j[key], key)
            # Every number the paper states has a row: about 60 of them have a counterpart here.
            self.assertGreater(j["numbers_agree"] + j["numbers_differ"], 55)
            sections = {s["id"]: s for s in rep["sections"]}
            for fig in ("fig02", "fig03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09", "fig11", "fig12",
                        "fig13", "fig14", "sec21", "sec3", "sens"):
                self.assertIn(fig, sections)
                for png in sections[fig]["figures"]:
                    self.assertGreater(os.path.getsize(os.path.join(out, png)), 1000, png)
                for csv in sections[fig]["data"]:
                    self.assertTrue(os.path.exists(os.path.join(out, csv)), csv)
            for fig, text in REQUIRED_CLAIMS.items():
                claims = {c["claim"]: c for c in sections[fig]["claims"]}
                self.assertIn(text, claims, fig)
                self.assertTrue(claims[text]["holds"], f"{fig}: {text}: {claims[text]['evidence']}")
            with open(os.path.join(out, "report.html")) as f:
                self.assertIn("data:image/png;base64,", f.read())
            with open(os.path.join(out, "report.md")) as f:
                md = f.read()
            self.assertIn("Fig. 13", md)

            # A rerun reuses everything (seconds, not minutes) and gives the same numbers.
            t0 = time.time()
            code, stdout, err = run("reproduce", "--quick", "--out", out, "--quiet", "--json", "--no-plot", timeout=600)
            self.assertEqual(code, 0, err)
            j2 = json.loads(stdout.strip().splitlines()[-1])
            self.assertEqual(j2["cases_cached"], j2["cases"])
            self.assertLess(time.time() - t0, max(30.0, 0.5 * first_run_s))
            for key in ("numbers_agree", "numbers_differ", "claims_hold", "claims_fail"):
                self.assertEqual(j2[key], j[key], key)

    def test_bad_plan_is_refused_with_its_line(self):
        with tempfile.TemporaryDirectory() as d:
            plan = os.path.join(d, "plan.toml")
            with open(plan, "w") as f:
                f.write('[[section]]\nid = "x"\ntitle = "t"\n[[section.number]]\nquantity = "q"\n'
                        'ours = "{nobed:Pp(6)}"\npaper = 1\ntolerance = 0\n')
            out = os.path.join(d, "out")
            code, stdout, err = run("reproduce", "--plan", plan, "--out", out, timeout=600)
            self.assertEqual(code, 2, err)
            self.assertIn("plan.toml:6:", err)
            self.assertIn("no bed or fines case is named 'nobed'", err)
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertFalse(os.path.exists(out), "output written for a refused plan")


if __name__ == "__main__":
    cli_common.take_executable()
    unittest.main(verbosity=2)
