# Type stubs of poresift's native module (python/src/*.cpp). Units: metres, seconds, newtons, pascals.
from os import PathLike
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatOrArray = Union[float, npt.NDArray[np.float64]]
Progress = Optional[Callable[[float, str], None]]
Path_ = Union[str, PathLike[str]]

__version__: str
RT0: float                 # sqrt(3) / (2 - sqrt(3)): three touching identical spheres
SEALING_OVERLAP: float     # delta/D at which three identical spheres close their throat
THROAT_STATUS: Tuple[str, str, str]
CONFIGURATIONS: Tuple[str, str, str, str]
CONSTRICTION_KINDS: Tuple[str, str, str]
FINE_STATUS: Tuple[str, str, str, str]

class InputError(ValueError):
    file: Optional[str]
    line: Optional[int]

def threshold_w(w: ArrayLike, overlap: ArrayLike = 0.0, triad: str = "SSS") -> FloatOrArray:
    """R_t = D/d_p of an extreme triad (SSS, LLL, SLL, SSL) of half-width w in [0, 1), every pair overlapping by overlap D."""
def threshold_w_paper(w: ArrayLike, triad: str = "SSS") -> FloatOrArray:
    """The paper's own Eqs. 1, 2, 4, 5 for the extreme triads (touching spheres)."""
def threshold_overlap(overlap: ArrayLike) -> FloatOrArray:
    """Eq. 7: R_t of identical spheres overlapping by delta/D (inf once sealed)."""
def throat_diameter_overlap(overlap: ArrayLike) -> FloatOrArray:
    """Eq. 6: d_p / D of identical spheres overlapping by delta/D."""
def overlap_for_rt(rt: ArrayLike) -> FloatOrArray:
    """The overlap delta/D at which R_t reaches rt (the inverse of Eq. 7)."""
def threshold_force(F: ArrayLike, E: ArrayLike, nu: ArrayLike = 0.3, D: ArrayLike = 0.004) -> FloatOrArray:
    """R_t of identical spheres of diameter D [m], Young's modulus E [Pa], Poisson's ratio nu pressed by a pair force F [N] (Hertz)."""
def overlap_from_force(F: ArrayLike, E: ArrayLike, nu: ArrayLike = 0.3, D: ArrayLike = 0.004) -> FloatOrArray:
    """Hertz's overlap delta/D under a pair force F [N]."""
def force_for_rt(rt: ArrayLike, E: ArrayLike, nu: ArrayLike = 0.3, D: ArrayLike = 0.004) -> FloatOrArray:
    """The pair force [N] at which R_t reaches rt."""
def triad_throat(centers: ArrayLike, radii: ArrayLike) -> Dict[str, Any]: ...
def triad_threshold(radii: ArrayLike, overlaps: ArrayLike, reference_diameter: float) -> FloatOrArray:
    """R_t = D/d_p of triads given by radii (M, 3) [m] and pair overlaps (M, 3) [m] (12, 13, 23; negative: gaps)."""

class Bed:
    def __init__(self, centers: ArrayLike, radii: ArrayLike, box: ArrayLike, periodic: str = "xy",
                 ids: Optional[ArrayLike] = None, types: Optional[ArrayLike] = None,
                 reference_diameter: float = 0.0, velocities: Optional[ArrayLike] = None) -> None: ...
    def __len__(self) -> int: ...
    @property
    def centers(self) -> npt.NDArray[np.float64]: ...      # (N, 3) [m], read-only view
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...        # (N,) [m]
    @property
    def ids(self) -> npt.NDArray[np.int64]: ...
    @property
    def types(self) -> npt.NDArray[np.int32]: ...
    @property
    def velocities(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def box(self) -> npt.NDArray[np.float64]: ...          # [[lo], [hi]] (2, 3) [m]
    @property
    def periodic(self) -> str: ...                         # "xy", "xyz", "" (none)
    @property
    def reference_diameter(self) -> float: ...             # D [m]

def read_bed(path: Path_, format: str = "auto", periodic: str = "xy", timestep: Optional[int] = None) -> Bed: ...
def write_bed(bed: Bed, path: Path_) -> None: ...
def to_vtk(bed: Bed, path: Path_) -> None: ...

class ThroatStudyRun:
    def __init__(self, bed: Bed, tessellation: str = "weighted", exclude_bottom: float = 2.0, exclude_top: float = 2.0,
                 contact_tolerance: float = 1e-4, reference_diameter: Optional[float] = None) -> None: ...
    def run(self, progress: Progress = None) -> str: ...
    @property
    def finished(self) -> bool: ...
    @property
    def bed(self) -> Bed: ...
    column_names: Tuple[str, ...]          # throats.csv's columns, in its order
    def column(self, name: str) -> npt.NDArray[Any]: ...   # categorical columns as codes
    def summary_json(self, R: Sequence[float] = ..., bed_label: str = "") -> str: ...
    def write(self, out: Path_, R: Sequence[float] = ..., bed_label: str = "") -> None: ...
    def passing_probability(self, R: ArrayLike) -> FloatOrArray: ...
    def tables(self) -> Dict[str, Dict[str, npt.NDArray[np.float64]]]: ...
    def overlaps(self) -> npt.NDArray[np.float64]: ...

class PercolationCheckpoint:
    @property
    def step(self) -> int: ...

class PercolationRun:
    def __init__(self, bed: Bed, R: float = 0.0, fines: int = 5000, time: float = 1.5, seed: int = 1, layer: float = 2.0,
                 floor: str = "remove", scheme: str = "synchronized", dt: float = 5e-6, fines_from: Optional[Bed] = None,
                 fine_distribution: str = "monodisperse", fine_width: float = 0.0,
                 snapshots: Optional[Sequence[float]] = None, sample_interval: float = 0.005, trap_window: float = 0.05,
                 trap_displacement: float = 0.01, exact: bool = False, limit_force: bool = True, threads: int = 0,
                 bed_label: str = "", fines_label: str = "", bed_youngs: Optional[float] = None,
                 bed_poisson: Optional[float] = None) -> None: ...
    def run(self, progress: Progress = None) -> str: ...
    @property
    def finished(self) -> bool: ...
    def checkpoint(self) -> PercolationCheckpoint: ...
    def restore(self, checkpoint: PercolationCheckpoint) -> None: ...
    def read_checkpoint(self, path: Path_) -> None: ...
    def write_checkpoint(self, out: Path_) -> None: ...
    def write(self, out: Path_, vtk: bool = True, out_label: str = "") -> None: ...
    def summary_json(self, out_label: str = "") -> str: ...
    def result(self) -> Dict[str, Any]: ...
