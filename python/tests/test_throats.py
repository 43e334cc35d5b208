"""The throats of a bed from Python equal the CLI's, bit for bit."""
import csv
import json
import math

import numpy as np
import pytest

import poresift


def read_throats_csv(path):
    with open(path) as f:
        rows = [r for r in f if not r.startswith("#")]
    return list(csv.DictReader(rows))


def test_python_throats_equal_the_cli_throats_csv(cli, settled_bed_path, tmp_path):
    cli("throats", settled_bed_path, "--out", tmp_path / "cli", "--no-plot", "--quiet", "--R", "6,7")
    rows = read_throats_csv(tmp_path / "cli" / "throats.csv")
    t = poresift.throats(settled_bed_path, R=[6, 7], progress=False)
    c = t.columns
    assert list(c) == list(rows[0])  # the same columns in the same order
    assert len(c["radius_m"]) == len(rows) > 100
    for name in ("sphere_id_1", "sphere_id_2", "sphere_id_3"):
        np.testing.assert_array_equal(c[name], [int(r[name]) for r in rows])
    for name in ("configuration", "status", "kind"):
        assert list(c[name]) == [r[name] for r in rows]
    assert list(c["in_contact"]) == [r["in_contact"] == "1" for r in rows]
    for name in ("radius_m", "center_x", "center_y", "center_z"):
        # %.17g round-trips: equal as doubles, bit for bit
        assert c[name].tolist() == [float(r[name]) for r in rows]
    assert c["R_throat"].tolist() == [float(r["R_throat"]) if r["R_throat"] else math.inf for r in rows]
    # The summary is the CLI's --json, and the files the CLI's files.
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert len(cli_summary) > 15
    assert t.summary == cli_summary  # every key, every number
    t.write(tmp_path / "py")
    assert (tmp_path / "py" / "throats.csv").read_bytes() == (tmp_path / "cli" / "throats.csv").read_bytes()


def test_passing_probability_is_the_cdf_of_the_throats(settled_bed_path):
    t = poresift.throats(settled_bed_path, progress=False)
    R = np.array([5.0, 6.0, 7.0, 8.0, 20.0])
    pp = t.passing_probability(R)
    rt = t.columns["R_throat"]
    np.testing.assert_allclose(pp, [(rt < r).mean() for r in R], atol=1.0 / len(rt))
    assert np.all(np.diff(pp) >= 0) and pp[-1] == 1.0
    assert t.R.shape == t.Pp.shape
    assert np.all(t.overlaps >= 0)


def test_to_pandas(settled_bed_path):
    import pandas as pd  # Debian python3-pandas (scripts/install-deps.sh)
    df = poresift.throats(settled_bed_path, progress=False).to_pandas()
    assert list(df.columns)[:4] == ["sphere_id_1", "sphere_id_2", "sphere_id_3", "configuration"]
    assert isinstance(df, pd.DataFrame)


def test_a_bed_too_small_is_refused():
    b = poresift.Bed([[0.001, 0.001, 0.001]] * 1, [0.001], [[0, 0, 0], [0.004, 0.004, 0.004]])
    with pytest.raises(poresift.InputError, match="bed: "):
        poresift.throats(b, progress=False)
    with pytest.raises(poresift.InputError, match="tessellation: 'voronoi'; allowed: weighted, delaunay"):
        poresift.throats(b, tessellation="voronoi", progress=False)


def test_cli_throats_do_not_depend_on_threads_or_slabs(cli, settled_bed_path, tmp_path):
    # The settled bed (400 spheres, two sizes) tiled 13 x 13 in x and y: 67,600 spheres, past the
    # 50,000 sites from which --threads 2 takes CGAL's parallel triangulation.
    lines = settled_bed_path.read_text().splitlines()
    header = [l for l in lines if l.startswith("#")]
    lo = [float(v) for v in next(l for l in header if l.startswith("# box_lo:")).split(":")[1].split()]
    hi = [float(v) for v in next(l for l in header if l.startswith("# box_hi:")).split(":")[1].split()]
    rows = list(csv.DictReader([l for l in lines if not l.startswith("#")]))
    n = 13
    L = [hi[0] - lo[0], hi[1] - lo[1]]
    out = [l for l in header if not l.startswith("# box_hi:")]
    out.insert(2, f"# box_hi: {lo[0] + n * L[0]!r} {lo[1] + n * L[1]!r} {hi[2]!r}")
    out.append("id,type,x,y,z,r")
    for j in range(n):
        for i in range(n):
            k = i + n * j
            for r in rows:
                out.append(f"{int(r['id']) + k * len(rows)},{r['type']},{float(r['x']) + i * L[0]!r},"
                           f"{float(r['y']) + j * L[1]!r},{r['z']},{r['r']}")
    bed = tmp_path / "tiled.csv"
    bed.write_text("\n".join(out) + "\n")
    runs = {"one": ["--threads", "1"], "two": ["--threads", "2"], "slabs": ["--threads", "2", "--slabs", "3"]}
    for name, args in runs.items():
        cli("throats", bed, *args, "--out", tmp_path / name, "--no-plot", "--quiet", "--json")
    want = (tmp_path / "one" / "throats.csv").read_bytes()
    assert want.count(b"\n") > 10 * 67600 // 2
    for name in ("two", "slabs"):
        for f in ("throats.csv", "summary.json", "passing_probability.csv"):
            assert (tmp_path / name / f).read_bytes() == (tmp_path / "one" / f).read_bytes(), (name, f)
