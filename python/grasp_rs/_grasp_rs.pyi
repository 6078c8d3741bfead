"""Typed stubs of the native module ``grasp_rs._grasp_rs`` (hand-written, checked by
``python -m mypy.stubtest grasp_rs._grasp_rs``)."""

import os
from collections.abc import Sequence
from typing import Any, Literal, TypedDict, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "GraspError",
    "InvalidInputError",
    "NoGraspError",
    "InternalError",
    "Polyhedron",
    "Robot",
    "stable_grasp",
    "rank_triples",
    "recheck",
    "Scene",
    "Plan",
    "plan",
    "plan_many",
    "verify",
    "_panic_for_tests",
]

__version__: str

_F64 = npt.NDArray[np.float64]
# A float64 ndarray or a (nested) sequence of floats; other ndarray dtypes raise TypeError.
_ArrayLike = _F64 | Sequence[float] | Sequence[Sequence[float]]
_Path = str | os.PathLike[str]

def _panic_for_tests() -> None:
    """Test hook: a Rust panic, raised as InternalError("internal error ...")."""

class GraspError(Exception):
    """Base class of every exception raised by grasp_rs."""

class InvalidInputError(GraspError, ValueError):
    """Input that is wrong; the message is the Rust error with its cause chain."""

class NoGraspError(GraspError):
    """No stable grasp (raised only with ``raise_on_failure=True``)."""

class InternalError(GraspError):
    """A Rust panic (a bug in grasp-rs): the message names the function, its input and the
    panic. Raised instead of pyo3's ``PanicException``."""

@final
class Polyhedron:
    """A closed polyhedron with planar polygon faces and outward normals."""

    def __new__(cls, vertices: _ArrayLike, faces: Sequence[Sequence[int]]) -> Polyhedron: ...
    @staticmethod
    def from_mesh(path: _Path) -> Polyhedron: ...
    @staticmethod
    def convex_hull(points: _ArrayLike) -> Polyhedron: ...
    @staticmethod
    def box(x: float, y: float, z: float) -> Polyhedron: ...
    @property
    def vertices(self) -> _F64: ...
    @property
    def faces(self) -> list[list[int]]: ...
    @property
    def normals(self) -> _F64: ...
    @property
    def offsets(self) -> _F64: ...
    @property
    def areas(self) -> _F64: ...
    @property
    def centroids(self) -> _F64: ...
    @property
    def repair(self) -> str: ...
    @property
    def volume(self) -> float: ...
    @property
    def centroid(self) -> _F64: ...
    @property
    def max_radius(self) -> float: ...
    def __len__(self) -> int: ...

@final
class Robot:
    """A URDF robot model; poses and Jacobians in the world frame."""

    @staticmethod
    def from_urdf(path: _Path) -> Robot: ...
    @staticmethod
    def from_urdf_string(urdf: str, mesh_dir: _Path | None = None) -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def limits(self) -> _F64: ...
    @property
    def base_pose(self) -> _F64: ...
    def set_base_pose(self, pose: _ArrayLike) -> None: ...
    def forward_kinematics(self, q: _ArrayLike) -> dict[str, _F64]: ...
    def jacobian(
        self,
        q: _ArrayLike,
        link: str,
        point: _ArrayLike | None = None,
        frame: Literal["world", "link"] = "world",
    ) -> _F64: ...
    def fingertip_jacobian(
        self,
        q: _ArrayLike,
        tips: Sequence[str] | None = None,
        offsets: _ArrayLike | None = None,
    ) -> _F64: ...
    def fingertip_positions(
        self,
        q: _ArrayLike,
        tips: Sequence[str] | None = None,
        offsets: _ArrayLike | None = None,
    ) -> _F64: ...

def stable_grasp(
    poly: Polyhedron,
    faces: tuple[int, int, int],
    mu: float,
    *,
    method: Literal["lp", "regions"] = "lp",
    quality: bool = True,
    raise_on_failure: bool = False,
) -> dict[str, Any]: ...
def rank_triples(
    poly: Polyhedron,
    mu: float,
    top: int = 10,
    *,
    method: Literal["lp", "regions"] = "lp",
) -> list[dict[str, Any]]: ...

class _McapStats(TypedDict):
    messages: int
    bytes: int
    channels: int

@final
class Scene:
    """A planning scene: robot, object with μ, obstacles, settings."""

    @staticmethod
    def load(path: _Path) -> Scene: ...
    @staticmethod
    def default() -> Scene: ...
    @staticmethod
    def from_text(text: str, json: bool = False, base_dir: _Path | None = None) -> Scene: ...
    @property
    def settings(self) -> dict[str, dict[str, Any]]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def faces(self) -> tuple[int, int, int] | None: ...

@final
class Plan:
    """A planning run: report, trace, MCAP writer."""

    @property
    def report(self) -> dict[str, Any]: ...
    @property
    def status(self) -> Literal["feasible", "infeasible", "no_stable_grasp"]: ...
    @property
    def q(self) -> _F64: ...
    @property
    def grasp(self) -> dict[str, Any] | None: ...
    @property
    def trace(self) -> dict[str, Any]: ...
    def write_mcap(self, path: _Path) -> _McapStats: ...
    def to_json(self) -> str: ...

def plan(
    scene: Scene,
    *,
    faces: tuple[int, int, int] | None = None,
    **settings: dict[str, Any],
) -> Plan: ...

def plan_many(
    items: Sequence[Scene | _Path], jobs: int | None = None, verify: bool = False
) -> list[dict[str, Any]]: ...
def verify(
    report: dict[str, Any] | str,
    *,
    friction_scale: float | None = None,
    accept_changed_files: bool = False,
    **settings: Any,
) -> dict[str, Any]: ...
def recheck(
    report: dict[str, Any] | str,
    *,
    accept_changed_files: bool = False,
) -> dict[str, Any] | None: ...
