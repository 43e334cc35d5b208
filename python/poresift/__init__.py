"""poresift: which fine particles pass through a packed bed of spheres, and which get trapped.

The closed-form trapping thresholds of Vyas et al. (Sections 2 and 3), beds from numpy arrays or
any file the CLI reads, their pore throats (weighted Delaunay, one constriction per facet, P_p(R)),
and fines percolating through a frozen bed: the same library the `poresift` command runs, with
numpy arrays in and out. Lengths are metres, times seconds, forces newtons, moduli pascals; a size
ratio R is D / d (D the bed's reference diameter).

    >>> import poresift
    >>> round(float(poresift.threshold_w(0.2)), 4)          # SSS triad at w = 0.2
    8.0801

Long runs (`percolate`, `make_bed`, `run_dem`, `reproduce`) release the GIL, show progress (a bar in a
terminal or a notebook; `progress=False` for none, or a callable (fraction, detail)), and turn
Ctrl-C (KeyboardInterrupt, a notebook's interrupt) into `poresift.Interrupted`, which carries a
checkpoint: the same call with `resume=` that checkpoint (or the checkpoint.json written into
`out`) continues it bit for bit. Bad input raises `poresift.InputError` (a ValueError) with the
message the CLI prints.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from collections.abc import Iterator, Mapping
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np

from . import _poresift
from ._poresift import (  # noqa: F401  (the public API)
    RT0,
    SEALING_OVERLAP,
    Bed,
    InputError,
    BedRecipeRun,
    PercolationCheckpoint,
    PercolationRun,
    ReproduceRun,
    SceneRun,
    ThroatStudyRun,
    __version__,
    force_for_rt,
    overlap_for_rt,
    overlap_from_force,
    read_bed,
    threshold_force,
    threshold_overlap,
    threshold_w,
    threshold_w_paper,
    throat_diameter_overlap,
    to_vtk,
    triad_threshold,
    write_bed,
)
from ._progress import Progress

PathLike = Union[str, "os.PathLike[str]"]
_DATA = Path(__file__).resolve().parent / "data"

__all__ = [
    "RT0", "SEALING_OVERLAP", "Bed", "BedRecipeRun", "BedResult", "DemResult", "InputError", "ReproduceRun",
    "SceneRun", "make_bed", "reproduce", "run_dem", "Interrupted", "PercolationCheckpoint", "PercolationRun",
    "Percolation", "ThroatStudyRun", "Throats", "force_for_rt", "overlap_for_rt", "overlap_from_force",
    "percolate", "read_bed", "threshold_force", "threshold_overlap", "threshold_triads", "threshold_w",
    "threshold_w_paper", "throat_diameter_overlap", "throats", "to_vtk", "triad_throat", "triad_threshold",
    "write_bed",
]


class Interrupted(KeyboardInterrupt):
    """A long run stopped by Ctrl-C at the end of a step. `checkpoint` continues it: pass it (or
    `path`, the checkpoint.json written into `out` when there was one) as `resume=` to the same call."""

    def __init__(self, message: str, checkpoint: Any, path: Optional[Path]) -> None:
        super().__init__(message)
        self.checkpoint = checkpoint
        self.path = path


# ---- closed forms -------------------------------------------------------------------------------

def threshold_triads(w: Any, overlap: Any = 0.0) -> Dict[str, Any]:
    """R_t = D / d_p of the four extreme triads SSS, LLL, SLL, SSL of a size distribution of
    half-width w (diameters (1 - w) D to (1 + w) D), every pair overlapping by `overlap` D
    (`poresift threshold --w W [--overlap X]`). Vectorised over w and overlap."""
    return {t: threshold_w(w, overlap, t) for t in ("SSS", "LLL", "SLL", "SSL")}


def triad_throat(centers: Any, radii: Any) -> Dict[str, Any]:
    """The pore throat of triads of spheres: centers (M, 3, 3) [m] and radii (M, 3) [m], or (3, 3)
    and (3,) for one triad. Returns radius (M,) [m] (0 when sealed, NaN when degenerate),
    signed_radius, center (M, 3), status (M,) as strings ('open', 'sealed', 'degenerate') and
    inside (M,) (the throat's centre lies in the triangle of centres). A million triads take
    about a tenth of a second: the loop is C++."""
    out = _poresift.triad_throat(centers, radii)
    if isinstance(out["status"], np.ndarray):
        out["status"] = np.asarray(_poresift.THROAT_STATUS)[out["status"]]
    return out


# ---- beds and throats ---------------------------------------------------------------------------

def _as_bed(bed: Union[Bed, PathLike], format: str = "auto", periodic: str = "xy",
            timestep: Optional[int] = None) -> Bed:
    if isinstance(bed, Bed):
        return bed
    if isinstance(bed, (str, os.PathLike)):
        return read_bed(os.fspath(bed), format=format, periodic=periodic, timestep=timestep)
    raise TypeError("bed: expected a poresift.Bed or the path of a bed file")


def _plot(script: str, *args: str) -> None:
    """Draws figures with the plot scripts the CLI uses (packaged under poresift/data/plots)."""
    subprocess.run([sys.executable, str(_DATA / "plots" / script), *args], check=True)


class _Columns(Mapping):
    """throats.csv's columns as arrays, each built (in C++) the first time it is read. The
    categorical columns come from the library as codes and are named here in one numpy step."""

    _NAMES = {"configuration": "CONFIGURATIONS", "status": "THROAT_STATUS", "kind": "CONSTRICTION_KINDS"}

    def __init__(self, run: ThroatStudyRun) -> None:
        self._run = run
        self._made: Dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._made:
            if name not in ThroatStudyRun.column_names:
                raise KeyError(name)
            a = self._run.column(name)
            if name in self._NAMES:
                a = np.asarray(getattr(_poresift, self._NAMES[name]))[a]
            self._made[name] = a
        return self._made[name]

    def __iter__(self) -> Iterator[str]:
        return iter(ThroatStudyRun.column_names)

    def __len__(self) -> int:
        return len(ThroatStudyRun.column_names)


class Throats:
    """The pore throats of a bed (`poresift throats`): `columns` (numpy arrays named and ordered as
    throats.csv's columns), `summary` (the dict `poresift throats --json` prints), P_p(R)."""

    def __init__(self, run: ThroatStudyRun, R: Sequence[float], bed_label: str) -> None:
        self.run = run
        self._R = list(R)
        self._label = bed_label
        self._columns: Optional[_Columns] = None

    @property
    def columns(self) -> "_Columns":
        """One array per column of throats.csv, made when first read: sphere_id_1..3,
        configuration (LLL/SLL/SSL/SSS), status (open/sealed), kind (apollonius/edge/clipped),
        in_contact (bool), radius_m, R_throat (D / d_p; inf when closed), center_x, center_y,
        center_z [m]. A mapping in the file's column order; dict(t.columns) makes them all."""
        if self._columns is None:
            self._columns = _Columns(self.run)
        return self._columns

    @property
    def summary(self) -> Dict[str, Any]:
        return json.loads(self.run.summary_json(self._R, self._label))

    def passing_probability(self, R: Any) -> Any:
        """P_p(R): the fraction of throats a fine of size ratio R = D / d_f passes (vectorised)."""
        return self.run.passing_probability(R)

    @property
    def R(self) -> np.ndarray:
        return self.run.tables()["passing_probability"]["R"]

    @property
    def Pp(self) -> np.ndarray:
        return self.run.tables()["passing_probability"]["Pp"]

    @property
    def overlaps(self) -> np.ndarray:
        """delta / D of the contacts in the analysed slab (delta > 0)."""
        return self.run.overlaps()

    @property
    def tables(self) -> Dict[str, Dict[str, np.ndarray]]:
        """passing_probability (R, Pp), overlap_pdf, throat_size_cdf: the CSV files' columns."""
        return self.run.tables()

    def to_pandas(self) -> Any:
        """The throats as a pandas DataFrame (needs pandas: Debian's python3-pandas)."""
        import pandas as pd  # optional dependency

        return pd.DataFrame(dict(self.columns))

    def write(self, out: PathLike, plot: bool = False) -> Path:
        """Writes the files `poresift throats --out` writes (throats.csv, summary.json, ...)."""
        self.run.write(os.fspath(out), self._R, self._label)
        if plot:
            _plot("throats.py", os.fspath(out))
        return Path(out)

    def __repr__(self) -> str:
        s = self.summary
        return f"poresift.Throats({len(self.columns['radius_m'])} throats of {s.get('spheres', '?')} spheres)"


def throats(bed: Union[Bed, PathLike], *, R: Optional[Sequence[float]] = None, tessellation: str = "weighted",
            exclude_bottom: float = 2.0, exclude_top: float = 2.0, reference_diameter: Optional[float] = None,
            contact_tolerance: float = 1e-4, out: Optional[PathLike] = None, plot: bool = False,
            format: str = "auto", periodic: str = "xy", timestep: Optional[int] = None,
            threads: int = 0, slabs: int = 1, memory_limit: float = 0.0,
            progress: Any = None) -> Throats:
    """The pore throats of a bed (`poresift throats BED`): a poresift.Bed or a bed file (poresift CSV,
    LAMMPS dump or data). R: size ratios whose P_p the summary names. exclude_bottom / exclude_top:
    bands left out at the floor and the free surface [D]. out: also write the CLI's files there.
    threads, slabs, memory_limit (GiB): as --threads, --slabs, --memory-limit; the results do not
    depend on them."""
    label = os.fspath(bed) if isinstance(bed, (str, os.PathLike)) else ""
    b = _as_bed(bed, format, periodic, timestep)
    run = ThroatStudyRun(b, tessellation=tessellation, exclude_bottom=exclude_bottom, exclude_top=exclude_top,
                         contact_tolerance=contact_tolerance, reference_diameter=reference_diameter,
                         threads=threads, slabs=slabs, memory_limit=memory_limit)
    with Progress(progress, "throats") as p:
        run.run(p.callback)
    result = Throats(run, R or [], label)
    if out is not None:
        result.write(out, plot=plot)
    return result


# ---- percolation --------------------------------------------------------------------------------

class Percolation:
    """A finished percolation run: `summary` (summary.json's dict), `series` (the time series:
    time_s, trapped_fraction, passed_fraction, mean_depth_over_D, ...), `fines` (position (N, 3),
    velocity, radius, status, ...), `depth` (the depth histogram with its fits), `snapshots`."""

    def __init__(self, run: PercolationRun, out_label: str) -> None:
        self.run = run
        self._out_label = out_label
        self._result = run.result()
        for key in ("series", "fines", "depth", "snapshots", "R", "n_fines", "time_s", "steps"):
            setattr(self, key, self._result[key])

    @property
    def summary(self) -> Dict[str, Any]:
        return json.loads(self.run.summary_json(self._out_label))

    @property
    def trapped_fraction(self) -> float:
        return float(self.series["trapped_fraction"][-1])

    @property
    def passed_fraction(self) -> float:
        return float(self.series["passed_fraction"][-1])

    def write(self, out: PathLike, vtk: bool = True, plot: bool = False) -> Path:
        """The files `poresift percolate --out` writes (summary.json, timeseries.csv, snapshots, ...)."""
        self.run.write(os.fspath(out), vtk, self._out_label or os.fspath(out))
        if plot:
            for s in self.snapshots:
                _plot("percolation.py", "snapshot", os.fspath(out), f"{s['time_s']:.4f}", f"{self.R:g}")
            _plot("percolation.py", "timeseries", os.fspath(out))
        return Path(out)

    def __repr__(self) -> str:
        return (f"poresift.Percolation({self.n_fines} fines, R = {self.R:.4g}, t = {self.time_s:.4g} s: "
                f"trapped {self.trapped_fraction:.4f}, passed {self.passed_fraction:.4f})")


def _checkpoint_file(resume: PathLike) -> str:
    p = Path(resume)
    return os.fspath(p / "checkpoint.json" if p.is_dir() else p)


def _interrupted(what: str, run: Any, out: Optional[PathLike], write: Any, at: str) -> Interrupted:
    checkpoint = run.checkpoint() if hasattr(run, "checkpoint") else None  # in memory: percolation's
    path = None
    if out is not None:
        write(os.fspath(out))
        path = Path(out) / "checkpoint.json"
    where = f"; checkpoint written to {path}" if path else ""
    return Interrupted(f"poresift.{what}: interrupted {at}{where}; the same call with resume= "
                       f"{'this exception.checkpoint' if path is None else repr(str(path))} continues it",
                       checkpoint, path)


def _run_to_end(what: str, run: Any, out: Optional[PathLike], progress: Any, step: Any, *args: Any) -> str:
    """run.run(*args, progress) with a progress display; Ctrl-C -> Interrupted with the checkpoint
    written into out (a bed recipe's and a DEM scene's checkpoints are files only)."""
    with Progress(progress, what) as p:
        try:
            run.run(*args, p.callback)
        except KeyboardInterrupt:
            if out is None:
                raise Interrupted(f"poresift.{what}: interrupted; pass out= to keep a checkpoint that resume= "
                                  "continues", None, None) from None
            raise _interrupted(what, run, out, run.write_checkpoint, step()) from None
    out_label = os.fspath(out) if out is not None else ""
    if out is not None:
        run.write(os.fspath(out), out_label)
    return out_label


def percolate(bed: Union[Bed, PathLike], R: Optional[float] = None, fines: int = 5000, time: float = 1.5,
              seed: int = 1, *, out: Optional[PathLike] = None, resume: Any = None, layer: float = 2.0,
              floor: str = "remove", scheme: str = "synchronized", dt: float = 5e-6,
              fines_from: Union[None, Bed, PathLike] = None, fine_distribution: str = "monodisperse",
              fine_width: float = 0.0, snapshots: Optional[Sequence[float]] = None,
              sample_interval: float = 0.005, trap_window: float = 0.05, trap_displacement: float = 0.01,
              exact: bool = False, limit_force: bool = True, threads: int = 0, reference_diameter: float = 0.0,
              bed_youngs: Optional[float] = None, bed_poisson: Optional[float] = None,
              vtk: bool = True, plot: bool = False, format: str = "auto", periodic: str = "xy",
              progress: Any = None) -> Percolation:
    """Fines percolating through a frozen bed (`poresift percolate --bed BED --R R ...`; the same
    options without the dashes). R = D / d_f; fines; time [s]; seed of the release positions.
    out: write the CLI's files there (and the checkpoint when interrupted). resume: a
    PercolationCheckpoint (Interrupted.checkpoint) or a checkpoint.json (or the folder holding it).
    bed_youngs [Pa], bed_poisson: the bed spheres' E and nu (--bed-youngs, --bed-poisson; None: the
    fines', 5e7 Pa and 0.4); a fine-bed contact takes the pair of the two materials.
    Returns a Percolation (numpy arrays); from the same seed its numbers equal the CLI's bit for bit."""
    bed_label = os.fspath(bed) if isinstance(bed, (str, os.PathLike)) else ""
    b = _as_bed(bed, format, periodic)
    if reference_diameter:
        b = Bed(b.centers, b.radii, b.box, b.periodic, ids=b.ids, types=b.types,
                reference_diameter=reference_diameter, velocities=b.velocities)
    fines_label = os.fspath(fines_from) if isinstance(fines_from, (str, os.PathLike)) else ""
    fb = None if fines_from is None else _as_bed(fines_from, format, periodic)
    run = PercolationRun(b, R=R or 0.0, fines=fines, time=time, seed=seed, layer=layer, floor=floor, scheme=scheme,
                         dt=dt, fines_from=fb, fine_distribution=fine_distribution, fine_width=fine_width,
                         snapshots=list(snapshots) if snapshots is not None else None,
                         sample_interval=sample_interval, trap_window=trap_window,
                         trap_displacement=trap_displacement, exact=exact, limit_force=limit_force, threads=threads,
                         bed_label=bed_label, fines_label=fines_label, bed_youngs=bed_youngs,
                         bed_poisson=bed_poisson)
    if isinstance(resume, PercolationCheckpoint):
        run.restore(resume)
    elif resume is not None:
        run.read_checkpoint(_checkpoint_file(resume))
    out_label = os.fspath(out) if out is not None else ""
    with Progress(progress, "percolate") as p:
        try:
            run.run(p.callback)
        except KeyboardInterrupt:
            step = run.checkpoint().step
            raise _interrupted("percolate", run, out, run.write_checkpoint, f"at step {step} (t = {step * dt:.6g} s)") from None
    result = Percolation(run, out_label)
    if out is not None:
        result.write(out, vtk=vtk, plot=plot)
    return result


# ---- beds from recipes, DEM scenes, the paper ---------------------------------------------------

class BedResult:
    """A bed made by a recipe: `bed` (a poresift.Bed), `summary` (summary.json's dict), `overlaps`."""

    def __init__(self, run: BedRecipeRun, out_label: str) -> None:
        self.run = run
        self.bed = run.bed()
        self.summary = json.loads(run.summary_json(out_label))
        self.overlaps = run.overlaps()

    def __repr__(self) -> str:
        return f"poresift.BedResult({len(self.bed)} spheres, packing fraction {self.summary.get('packing_fraction')})"


def make_bed(recipe: PathLike, particles: Optional[int] = None, seed: Optional[int] = None, *,
             out: Optional[PathLike] = None, resume: Optional[PathLike] = None, threads: int = 0,
             progress: Any = None) -> BedResult:
    """A packed bed from a recipe (TOML; studies/beds/ has the paper's): `poresift bed --config RECIPE
    [--particles N] [--seed S]`. Gravity settling from a lattice, or overburden compression of an LS
    packing. out: write bed.csv, bed.vtp, overlap_pdf.csv, summary.json there (and the checkpoint
    when interrupted; a checkpoint left there is continued, as the CLI does). resume: a checkpoint.json."""
    if resume is None and out is not None and (Path(out) / "checkpoint.json").is_file():
        resume = Path(out) / "checkpoint.json"
    run = BedRecipeRun(os.fspath(recipe), particles=particles, seed=seed, threads=threads,
                       resume=None if resume is None else _checkpoint_file(resume))
    out_label = _run_to_end("make_bed", run, out, progress, lambda: f"in stage {run.stage}")
    return BedResult(run, out_label)


class DemResult:
    """A finished DEM scene: `summary` (summary.json's dict), `series` (the time series' columns as
    arrays), `final` (the particles as a poresift.Bed)."""

    def __init__(self, run: SceneRun, out_label: str) -> None:
        self.run = run
        r = run.result()
        self.series = r["series"]
        self.final = r["final"]
        self.summary = json.loads(run.summary_json(out_label))

    def __repr__(self) -> str:
        return f"poresift.DemResult({len(self.final)} particles, t = {self.summary.get('simulated_time', '?')} s)"


def run_dem(scene: PathLike, *, steps: Optional[int] = None, time: Optional[float] = None,
            out: Optional[PathLike] = None, resume: Optional[PathLike] = None, threads: int = 0,
            progress: Any = None) -> DemResult:
    """Runs a DEM scene (TOML; format in include/poresift/io/scene_toml.hpp): `poresift dem SCENE`.
    steps / time: the run length (overrides the scene). out: timeseries.csv, final.csv, summary.json,
    snapshots (and the checkpoint when interrupted). resume: a checkpoint.json written into out."""
    run = SceneRun(os.fspath(scene), steps=steps, time=time, threads=threads,
                   resume=None if resume is None else _checkpoint_file(resume))
    out_label = _run_to_end("run_dem", run, out, progress, lambda: f"at step {run.step}",
                            None if out is None else os.fspath(out))
    return DemResult(run, out_label)


def reproduce(out: PathLike = "reproduce", quick: bool = True, *, plan: Optional[PathLike] = None, jobs: int = 0,
              plot: bool = True, progress: Any = None) -> Dict[str, Any]:
    """Every figure and number of the paper with a report that sets ours beside theirs
    (`poresift reproduce [--quick]`): report.md, report.html, report.json in out; finished work under
    out is reused, and an interrupted call continues when called again. Returns the summary
    (`poresift reproduce --json`)."""
    def draw(thresholds_dir: str, manifest: str) -> None:
        _plot("thresholds.py", thresholds_dir)
        _plot("reproduce.py", manifest)

    plan_path = os.fspath(plan) if plan is not None else os.fspath(_DATA / "studies" / "paper.toml")
    run = ReproduceRun(plan_path, os.fspath(out), quick=quick, jobs=jobs, draw_figures=draw if plot else None)

    def lines(fraction: float, detail: str) -> None:
        print(detail, file=sys.stderr)

    callback = lines if progress is None else (None if progress is False else progress)
    try:
        run.run(callback)
    except KeyboardInterrupt:
        raise Interrupted(f"poresift.reproduce: interrupted; finished beds and runs are kept under {out}: the same "
                          "call continues", None, Path(out)) from None
    return json.loads(run.summary_json())
