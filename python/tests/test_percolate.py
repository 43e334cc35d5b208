"""Fines runs from Python: the CLI's numbers for the same seed, and Ctrl-C into a checkpoint that
resume= continues bit for bit."""
import json
import os
import signal

import numpy as np
import pytest

import poresift

from conftest import stable


def test_percolate_equals_the_cli_for_the_same_seed(cli, lattice_bed_path, tmp_path):
    cli("percolate", "--bed", lattice_bed_path, "--R", "7", "--fines", "150", "--time", "0.06", "--seed", "5",
        "--threads", "2", "--no-plot", "--quiet", "--out", tmp_path / "cli")
    r = poresift.percolate(str(lattice_bed_path), R=7, fines=150, time=0.06, seed=5, threads=1,
                           out=tmp_path / "py", progress=False)
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert stable(r.summary) == stable(cli_summary)
    for name in ("timeseries.csv", "snapshot_t0.0600.csv", "depth_t0.0600.csv", "exits.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # The arrays are the files' numbers.
    assert r.fines["position"].shape == (150, 3)
    assert r.series["trapped_fraction"][-1] == cli_summary["trapped_fraction"]
    assert r.trapped_fraction + r.passed_fraction <= 1.0
    assert sum(r.depth["count"]) == r.depth["present"]


def run_kwargs(bed):
    return dict(bed=str(bed), R=7, fines=200, time=0.4, seed=3, threads=1)


def test_ctrl_c_gives_a_checkpoint_that_resume_continues_bit_for_bit(lattice_bed_path, tmp_path):
    whole = poresift.percolate(**run_kwargs(lattice_bed_path), progress=False)

    calls = []

    def interrupt_once(fraction, detail):  # a real SIGINT, as Ctrl-C sends it, once the run is under way
        calls.append(fraction)
        if len(calls) == 1:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(poresift.Interrupted) as e:
        poresift.percolate(**run_kwargs(lattice_bed_path), out=tmp_path / "run", progress=interrupt_once)
    assert isinstance(e.value, KeyboardInterrupt)
    assert 0 < e.value.checkpoint.step < 0.4 / 5e-6
    assert e.value.path == tmp_path / "run" / "checkpoint.json" and e.value.path.exists()
    assert "resume=" in str(e.value)

    for resume in (e.value.checkpoint, e.value.path, tmp_path / "run"):
        resumed = poresift.percolate(**run_kwargs(lattice_bed_path), resume=resume, progress=False)
        for key in whole.series:
            np.testing.assert_array_equal(resumed.series[key], whole.series[key])
        for key in whole.fines:
            np.testing.assert_array_equal(resumed.fines[key], whole.fines[key])


def test_an_exception_in_the_progress_callback_stops_the_run_and_is_raised(lattice_bed_path):
    def fail(fraction, detail):
        raise RuntimeError("from the callback")

    with pytest.raises(RuntimeError, match="from the callback"):
        poresift.percolate(**run_kwargs(lattice_bed_path), progress=fail)


def test_progress_reaches_one(lattice_bed_path):
    seen = []
    poresift.percolate(**run_kwargs(lattice_bed_path), progress=lambda f, d: seen.append(f))
    assert seen and seen[-1] == pytest.approx(1.0) and all(0 <= f <= 1 for f in seen)


@pytest.mark.parametrize("kwargs, message", [
    (dict(floor="hole"), "floor: 'hole'; allowed: remove, reenter, wall"),
    (dict(scheme="fast"), "scheme: 'fast'; allowed: synchronized, standard"),
    (dict(fine_distribution="normal"), "fine_width must be > 0"),
    (dict(R=None), "R is required"),
    (dict(snapshots=[0.5]), "snapshots: "),
])
def test_bad_options_raise_input_error_and_write_nothing(lattice_bed_path, tmp_path, kwargs, message):
    args = run_kwargs(lattice_bed_path)
    args.update(kwargs)
    with pytest.raises(poresift.InputError) as e:
        poresift.percolate(**args, out=tmp_path / "out", progress=False)
    assert message in str(e.value)
    assert not (tmp_path / "out").exists()


def test_bed_material_keywords_reach_the_summary(lattice_bed_path, tmp_path):
    args = dict(bed=str(lattice_bed_path), R=7, fines=40, time=0.03, seed=3, threads=1, progress=False)
    r = poresift.percolate(**args, bed_youngs=1e9, bed_poisson=0.3, out=tmp_path / "out")
    for summary in (r.summary, json.loads((tmp_path / "out" / "summary.json").read_text())):
        assert summary["materials"]["bed"]["youngs_modulus"] == 1e9
        assert summary["materials"]["bed"]["poisson_ratio"] == 0.3
        assert summary["materials"]["fines"]["youngs_modulus"] == 5e7
        assert summary["materials"]["fines"]["poisson_ratio"] == 0.4
    plain = poresift.percolate(**args)
    assert plain.summary["materials"]["bed"] == plain.summary["materials"]["fines"]
    assert (r.summary["time_step"]["steps_per_contact_at_1m_s"]
            < plain.summary["time_step"]["steps_per_contact_at_1m_s"])


@pytest.mark.parametrize("kwargs, message", [
    (dict(bed_poisson=0.7), "bed_poisson: 0.7 is outside the allowed interval [0, 0.5)"),
    (dict(bed_poisson=-0.1), "bed_poisson: -0.1 is outside the allowed interval [0, 0.5)"),
    (dict(bed_youngs=0.0), "bed_youngs: 0 must be positive and finite"),
    (dict(bed_youngs=float("inf")), "bed_youngs: inf must be positive and finite"),
])
def test_bad_bed_material_raises_input_error(lattice_bed_path, tmp_path, kwargs, message):
    with pytest.raises(poresift.InputError) as e:
        poresift.percolate(**run_kwargs(lattice_bed_path), **kwargs, out=tmp_path / "out", progress=False)
    assert message in str(e.value)
    assert not (tmp_path / "out").exists()


def test_resume_from_another_config_is_refused(lattice_bed_path, tmp_path):
    with pytest.raises(poresift.Interrupted) as e:
        poresift.percolate(**run_kwargs(lattice_bed_path), out=tmp_path / "run",
                           progress=lambda f, d: (_ for _ in ()).throw(KeyboardInterrupt))
    other = run_kwargs(lattice_bed_path)
    other["seed"] = 4
    with pytest.raises(poresift.InputError, match="resume: "):
        poresift.percolate(**other, resume=e.value.path, progress=False)


def test_the_gil_is_free_while_a_run_runs(lattice_bed_path):
    """Another Python thread goes on while a run runs (the GIL is released but for the 50 ms polls)."""
    import threading
    import time

    # This thread's spin rate alone, to compare with its rate while the run runs.
    spins, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.1:
        spins += 1
    alone = spins / (time.perf_counter() - t0)

    done = threading.Event()
    result = {}

    def work():
        result["run"] = poresift.percolate(**run_kwargs(lattice_bed_path), progress=False)
        done.set()

    thread = threading.Thread(target=work)
    spins = 0
    start = time.perf_counter()
    thread.start()
    while not done.is_set():
        spins += 1  # pure Python: runs only while this thread holds the GIL
        time.perf_counter()
    elapsed = time.perf_counter() - start
    thread.join()
    assert result["run"].n_fines == 200
    # Held for the run, the GIL would leave this thread a few milliseconds of the run's time.
    assert elapsed > 0.05
    assert spins / elapsed > 0.2 * alone, (spins / elapsed, alone)
