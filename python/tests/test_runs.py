"""Beds from recipes, DEM scenes and reproduce from Python: the CLI's results, and Ctrl-C resume."""
import json
import os
import signal

import numpy as np
import pytest

import poresift
from conftest import SOURCE, stable

RECIPE = SOURCE / "studies" / "beds" / "settled-w0.2.toml"
SCENE = SOURCE / "tests" / "regression" / "inputs" / "scene.toml"


def test_make_bed_equals_the_cli(cli, tmp_path):
    cli("bed", "--config", RECIPE, "--particles", "150", "--seed", "2", "--threads", "2", "--quiet", "--out", tmp_path / "cli")
    r = poresift.make_bed(RECIPE, particles=150, seed=2, threads=1, out=tmp_path / "py", progress=False)
    assert len(r.bed) == 150
    assert (tmp_path / "py" / "bed.csv").read_bytes() == (tmp_path / "cli" / "bed.csv").read_bytes()
    assert stable(r.summary) == stable(json.loads((tmp_path / "cli" / "summary.json").read_text()))
    assert np.all(r.overlaps >= 0)


def test_make_bed_interrupted_resumes_to_the_same_bed(tmp_path):
    whole = poresift.make_bed(RECIPE, particles=150, seed=2, progress=False)
    seen = []

    def interrupt(fraction, detail):
        seen.append(fraction)
        if len(seen) == 1:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(poresift.Interrupted) as e:
        poresift.make_bed(RECIPE, particles=150, seed=2, out=tmp_path / "b", progress=interrupt)
    assert e.value.path.exists()
    resumed = poresift.make_bed(RECIPE, particles=150, seed=2, out=tmp_path / "b", progress=False)  # finds the checkpoint
    np.testing.assert_array_equal(resumed.bed.centers, whole.bed.centers)
    assert not (tmp_path / "b" / "checkpoint.json").exists()


def test_run_dem_equals_the_cli(cli, tmp_path):
    cli("dem", SCENE, "--steps", "6000", "--threads", "1", "--quiet", "--out", tmp_path / "cli")
    r = poresift.run_dem(SCENE, steps=6000, out=tmp_path / "py", progress=False)
    for name in ("timeseries.csv", "final.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert stable(r.summary) == stable(json.loads((tmp_path / "cli" / "summary.json").read_text()))
    assert len(r.final) == r.summary["particles"]
    lengths = {len(v) for v in r.series.values()}
    assert len(lengths) == 1 and lengths.pop() == 3  # steps 0, 2500, 5000


@pytest.mark.parametrize("call, message", [
    (lambda: poresift.make_bed("/nonexistent.toml"), "recipe: no such file"),
    (lambda: poresift.make_bed(RECIPE, particles=1), "particles must be >= 2"),
    (lambda: poresift.run_dem(SCENE, steps=10, time=1.0), "steps and time exclude each other"),
    (lambda: poresift.reproduce("/tmp/x", plan="/nonexistent.toml", progress=False), "plan: "),
])
def test_bad_input(call, message):
    with pytest.raises(poresift.InputError) as e:
        call()
    assert message in str(e.value)


def test_a_recipe_error_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("nonsense_key = 3\n" + RECIPE.read_text())
    with pytest.raises(poresift.InputError) as e:
        poresift.make_bed(bad, progress=False)
    assert e.value.file == str(bad) and e.value.line is not None


def test_reproduce_quick_gives_the_cli_report(tmp_path):
    """The whole paper at reduced size from Python: its report equals the golden one of
    `poresift reproduce --quick` (tests/regression/golden), numbers and claims alike."""
    import sys
    sys.path.insert(0, str(SOURCE / "tests" / "regression"))
    import golden

    out = tmp_path / "reproduce"
    summary = poresift.reproduce(out, quick=True, plan=SOURCE / "studies" / "paper.toml", plot=False, progress=False)
    assert summary["claims_hold"] > 0 and summary["quick"] is True
    recorded = SOURCE / "tests" / "regression" / "golden" / "reproduce-quick" / "files"
    for name in ("report.json", "report.md"):
        got = golden.normalise_file(str(out / name), str(tmp_path))
        assert got == (recorded / name).read_bytes(), name
