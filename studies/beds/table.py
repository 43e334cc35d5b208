#!/usr/bin/python3
"""The measured table of docs/beds.md: one row per bed directory written by
`poresift bed --config studies/beds/CASE.toml --out ROOT/CASE`, from its summary.json.

Usage: studies/beds/table.py ROOT [--paper]   (ROOT: the folder the beds were written to)
Prints a Markdown table: case, N, wall time (s, of the run itself; how it ran), steps, bulk phi, height (D),
mean and max delta/D, coordination, sigma_zz / P (compressed beds) or sigma_zz / (rho phi g H / 2)
(settled beds: the weight of the bed over the floor, halved: the mean over the height), and for
compressed beds the force-balance estimate of the mean overlap (compression.hpp) and E/P.
"""
import json
import os
import sys

# What the paper says about each bed (Vyas et al., Secs. 2.1, 3.2-3.3): phi and height for the
# settled beds, the mean delta/D for the compressed ones.
PAPER = {
    "settled-w0": "phi 0.624, H 25-30 D",
    "settled-w0.1": "H 25-30 D",
    "settled-w0.2": "H 25-30 D",
    "settled-w0.3": "H 25-30 D",
    "settled-w0.4": "H 25-30 D",
    "settled-w0.5": "phi 0.655, H 25-30 D",
    "ls-E1e8-P1e3": "3 %",
    "ls-E5e8-P1e3": "1 %",
    "ls-E1e9-P1e3": "0.65 %",
    "ls-E1e10-P1e3": "0.15 %",
    "ls-E1e8-P1e4": "~half > 13.4 % (sealed)",
    "ls-E5e8-P1e4": "4.7 %",
    "ls-E1e9-P1e4": "3.0 %",
    "ls-E1e10-P1e4": "0.7 %",
    "ls-E5e8-P5e3": "E/P = 1e5: same PDF",
    "ls-E1e10-P1e5": "E/P = 1e5: same PDF",
    "ls-target-overlap-1pct": "1 % (E 0.5 GPa, P 1e3)",
}
for cs in ("0.1", "0.25", "0.5", "0.75", "0.9"):
    PAPER[f"bidisperse-cs{cs}"] = "phi 0.624, 20x20x32 D"


def main():
    root = sys.argv[1]
    rows = []
    for case in sorted(os.listdir(root)):
        f = os.path.join(root, case, "summary.json")
        if not os.path.isfile(f):
            continue
        with open(f) as fh:
            j = json.load(fh)
        # DEM steps (the LS stage counts events, not steps).
        steps = sum(s["steps"] for s in j["stages"] if not s["name"].startswith("Lubachevsky"))
        szz = j["stress"][2][2]
        if j.get("pressure"):
            load = f"{szz / j['pressure']:.4f}"
            fb = f"{j['force_balance_overlap_trace']:.3g}"
            ep = f"{j['E_over_P']:.3g}"
        else:
            weight = 2500 * j["packing_fraction"] * 9.81 * j["height"] * j["reference_diameter"] / 2
            load = f"{szz / weight:.3f} (weight)"
            fb = ep = ""
        # How the wall time was taken: --threads 2 runs were the measurements (under the lock);
        # --threads 1 runs were made at nice 19 beside other work (their time is not a measurement);
        # a compression from a given packing leaves out the LS growth.
        how = "2 thr" if j.get("threads") == 2 else f"{j.get('threads')} thr, nice"
        if j.get("packing") not in (None, "grown (packing.csv)"):
            how += ", LS packing given"
        rows.append(f"| {case} | {j['n_particles']} | {j['wall_time']:.0f} ({how}) | {steps} | {j['packing_fraction']:.4f} | "
                    f"{j['height']:.2f} | {j['mean_overlap']:.3g} | {j['max_overlap']:.3g} | {j['coordination']:.2f} | "
                    f"{load} | {fb} | {ep} | {PAPER.get(case, '')} |")
    print("| case | N | wall (s) | steps | phi (bulk) | height (D) | mean delta/D | max delta/D | z | "
          "sigma_zz / P | force balance delta/D | E/P | paper |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
