"""The multi-case figures of `poresift reproduce`, in the paper's numbering and style, from the
CSV files the C++ writes into each section's directory. One run draws every figure listed in the
manifest (DIR/figures.json) that `poresift reproduce` writes.
Usage: reproduce.py DIR/figures.json"""
import csv
import json
import sys

import paper_style as ps
import matplotlib.pyplot as plt
import numpy as np

LINES = ["k-", "b-", "r-", "g-", "m-", "c-", "y-"]


def passing(fig):
    c = ps.read_csv(fig["csv"])
    f, ax = plt.subplots(figsize=(5.5, 4.2))
    for k, s in enumerate(fig["series"]):
        style = "k--" if s["dashed"] else LINES[k % len(LINES)]
        ax.plot(c["R"], c[s["case"]], style, lw=1.6, label=s["label"] + (" (PD)" if s["dashed"] else ""))
    ax.axvline(ps.RT0, color="r", ls="--", lw=1.0)
    ax.set_xlim(5, 12)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(r"$R = D/d_f$")
    ax.set_ylabel(r"$P_p$")
    ax.set_title(fig["title"], fontsize=11)
    ax.legend(loc="lower right", fontsize=8)
    ps.save(f, fig["out"])


def overlaps(fig):
    rows = {}
    with open(fig["csv"]) as fh:
        for r in csv.DictReader(ln for ln in fh if not ln.startswith("#")):
            rows.setdefault(r["case"], []).append((float(r["overlap_over_D"]), float(r["pdf"])))
    f, ax = plt.subplots(figsize=(5.5, 4.2))
    for k, s in enumerate(fig["series"]):
        xy = np.array(rows.get(s["case"], [(np.nan, np.nan)]))
        ax.plot(100 * xy[:, 0], xy[:, 1] / 100, LINES[k % len(LINES)], lw=1.6, label=s["label"])
    ax.set_xscale("log")
    ax.set_xlabel(r"$\delta/D$ (%)")
    ax.set_ylabel("PDF (per % of D)")
    ax.set_title(fig["title"], fontsize=11)
    ax.legend(loc="best", fontsize=8)
    ps.save(f, fig["out"])


def configurations(fig):
    kinds = ["LLL", "SLL", "SSL", "SSS"]
    rows = {}
    with open(fig["csv"]) as fh:
        for r in csv.DictReader(ln for ln in fh if not ln.startswith("#")):
            rows[r["case"]] = [float(r[k]) for k in kinds]
    f, ax = plt.subplots(figsize=(6.0, 4.2))
    n = len(fig["series"])
    width = 0.8 / max(n, 1)
    x = np.arange(len(kinds))
    for k, s in enumerate(fig["series"]):
        ax.bar(x + (k - (n - 1) / 2) * width, rows[s["case"]], width, label=s["label"])
    ax.set_xticks(x)
    ax.set_xticklabels(kinds)
    ax.set_ylabel("relative frequency")
    ax.set_title(fig["title"], fontsize=11)
    ax.legend(loc="upper left", fontsize=8)
    ps.save(f, fig["out"])


def comment_value(path, key):
    with open(path) as fh:
        line = fh.readline()
    at = line.find(key)
    return float(line[at + len(key):].split()[0].rstrip(";,")) if at >= 0 else None


def snapshots(fig):
    panels = fig["series"]
    f, axes = plt.subplots(1, len(panels), figsize=(2.2 * len(panels), 6.0), sharey=True, squeeze=False)
    depth_max = 0.0
    for ax, p in zip(axes[0], panels):
        c = ps.read_csv(p["snapshot"])
        D = comment_value(p["snapshot"], "units of D = ")
        top = comment_value(p["snapshot"], "free surface z = ")
        floor = comment_value(p["snapshot"], "floor at z = ")
        x = c["x_m"] / D if len(c["x_m"]) else np.array([])
        height = -c["depth_over_D"] if len(c["depth_over_D"]) else np.array([])
        ax.plot(x, height, "r.", ms=1.2, alpha=0.7, rasterized=True)
        h = ps.read_csv(p["depth"])
        xmax = max(x.max() if len(x) else 1.0, 1.0)
        if len(h["count"]) and h["count"].max() > 0:
            ax.plot(h["count"] * 0.9 * xmax / h["count"].max(), -h["depth_mid_over_D"], "k-", lw=1.4)
        ax.axhline(0.0, color="0.5", lw=0.8, ls=":")
        ax.set_xlim(0, xmax)
        if top is not None and floor is not None:
            depth_max = max(depth_max, (top - floor) / D)
        ax.set_xlabel(r"$x/D$")
        ax.set_title("%s\ntrapped %.0f %%" % (p["label"], 100 * p["trapped_fraction"]), fontsize=9)
    axes[0][0].set_ylabel(r"$z/D$ (free surface at 0)")
    axes[0][0].set_ylim(-max(depth_max, 1.0), 2.5)
    f.suptitle(fig["title"], fontsize=11)
    ps.save(f, fig["out"])


def main():
    ps.apply()
    with open(sys.argv[1]) as fh:
        manifest = json.load(fh)
    draw = {"passing": passing, "overlaps": overlaps, "configurations": configurations, "snapshots": snapshots}
    for fig in manifest["figures"]:
        draw[fig["kind"]](fig)


if __name__ == "__main__":
    main()
