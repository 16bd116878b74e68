"""Type stubs of the native module ancf._ancf (re-exported by ``ancf``).

Units are in the names: m, kg, N·m, kPa (signed pressures: + feeds chamber 1, − chamber 2),
degrees for base angles, rad for tip angles. Arrays are numpy float64 unless noted; S is the
number of sections, n the number of nodes, m the number of trajectory points. Array
arguments accept lists, tuples and any array-like numpy converts.

Design tools: ``Robot.workspace`` (Monte Carlo workspace, as ``ancf workspace``),
``identify_flexural`` and ``identify_chambers`` (section parameters from bench tests, as
``ancf identify``).

The rig: ``Rig`` (the regulator board live, over the same protocol client as ``ancf send``;
a Rust heartbeat thread keeps its watchdog fed; vents on close), ``RigStatus``, ``RigInfo``,
``RigError``.
"""

import os
from typing import Any, Literal, Mapping, Optional, Sequence, Union, final, overload

import numpy as np
import numpy.typing as npt

__all__ = [
    "NODE_CAPACITY",
    "ActuationJacobian",
    "AncfError",
    "CalibrationResult",
    "ChambersResult",
    "ConvergenceError",
    "Controller",
    "FlexuralResult",
    "ForwardResult",
    "InverseResult",
    "Rig",
    "RigError",
    "RigInfo",
    "RigStatus",
    "Robot",
    "SpatialForwardResult",
    "SpatialInverseResult",
    "SpatialReplayResult",
    "SpatialRobot",
    "SpatialTrackResult",
    "Tracker",
    "TrackResult",
    "UnreachableError",
    "WorkspaceResult",
    "__version__",
    "calibrate",
    "identify_chambers",
    "identify_flexural",
]

__version__: str
#: Most nodes (1 + total elements) a robot may have.
NODE_CAPACITY: int

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]
_ArrayLike = Union[npt.ArrayLike, Sequence[float]]
_Start = Union["ForwardResult", "InverseResult"]

class AncfError(RuntimeError):
    """Base class of the solver errors of ancf (bad input raises ValueError instead)."""

class ConvergenceError(AncfError):
    """No equilibrium found: Newton did not converge, the tangent became singular, or the
    load path met a limit point. The message is the Rust solver's."""

class UnreachableError(AncfError):
    """No solution within the pressure limits puts the tip at the target (for this payload
    and base angle), or, from a start, the solution branch folds before the target."""

class RigError(AncfError):
    """The rig failed: the handshake did not succeed, the board stopped answering (the rig
    then tried to vent and stays failed: every later call raises this), or it is closed."""

@final
class Robot:
    """A validated planar multi-section robot with its solver (immutable).

    Every solve releases the GIL. Bad input raises ValueError (wrong counts or shapes, NaN,
    a pressure above its limit, a negative payload, unknown robot keys); wrong argument
    types raise TypeError.
    """

    @staticmethod
    def paper() -> Robot:
        """The paper's two-section robot: 2 × 0.1528 m, 4 elements each, EI = 0.0231 and
        0.0184 N·m², 0.5 kg/m (assumed), 200 kPa, hanging down (base −90°)."""
    @staticmethod
    def from_toml(path: Union[str, os.PathLike[str]]) -> Union[Robot, SpatialRobot]:
        """Reads a TOML robot file (unknown keys are errors); a ``SpatialRobot`` for a file
        with ``dimensions = 3``. OSError if unreadable."""
    @staticmethod
    def from_toml_str(text: str) -> Union[Robot, SpatialRobot]:
        """Parses the TOML text of a robot file (a ``SpatialRobot`` for ``dimensions = 3``)."""
    @property
    def dimensions(self) -> int:
        """2 (planar; spatial robot files give a ``SpatialRobot``)."""
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Robot:
        """A robot from the robot file's keys: optional ``gravity_m_s2`` (m/s²), optional
        ``base`` = {``angle_deg``, ``offset_m``}, and ``section``: a list of
        {``length_m``, ``elements``, ``ei_n_m2``, ``ea_n`` (optional, N),
        ``linear_density_kg_m``, ``chamber_coefficients_m3``, ``max_pressure_kpa``}."""
    def to_dict(self) -> dict[str, Any]:
        """The robot file's keys and values (``Robot.from_dict`` gives the robot back)."""
    def to_toml(self) -> str:
        """The robot as a commented TOML robot file (parses back exactly)."""
    @property
    def sections(self) -> int:
        """Number of sections S."""
    @property
    def node_count(self) -> int:
        """Nodes n of the discretised backbone (1 + Σ elements)."""
    @property
    def length_m(self) -> float:
        """Total flexible length, m."""
    @property
    def base_angle_deg(self) -> float:
        """Base angle, degrees counter-clockwise from +x (−90 hangs down)."""
    @property
    def gravity_m_s2(self) -> float:
        """Gravity along −y, m/s²."""
    @property
    def max_pressures_kpa(self) -> _F64:
        """Pressure limit per section, kPa, shape (S,)."""
    def with_base_angle_deg(self, base_angle_deg: float) -> Robot:
        """The same robot with another base angle, degrees."""
    def forward(
        self,
        pressures_kpa: Optional[_ArrayLike] = None,
        torques_n_m: Optional[_ArrayLike] = None,
        payload_kg: float = 0.0,
        base_angle_deg: Optional[float] = None,
        *,
        start: Optional[_Start] = None,
    ) -> ForwardResult:
        """Equilibrium under signed pressures (kPa) or section torques (N·m; exactly one),
        one per section, with ``payload_kg`` at the tip. ``start`` warm-starts along the
        load path from a previous result of this robot. Raises ValueError for bad input,
        ConvergenceError if no equilibrium is found."""
    def inverse(
        self,
        target_m: _ArrayLike,
        payload_kg: float = 0.0,
        base_angle_deg: Optional[float] = None,
        *,
        target_angle_rad: Optional[float] = None,
        start: Optional[_Start] = None,
    ) -> InverseResult:
        """Pressures that put the tip at ``target_m`` = (x, y), m (3 sections: also
        ``target_angle_rad``). Cold: the stable, forward-consistent solution with the
        smallest largest relative pressure. With ``start``: the solution continuous with
        it. Raises UnreachableError, ConvergenceError or ValueError."""
    def inverse_all(
        self,
        target_m: _ArrayLike,
        payload_kg: float = 0.0,
        base_angle_deg: Optional[float] = None,
        *,
        target_angle_rad: Optional[float] = None,
    ) -> list[InverseResult]:
        """All distinct stable, forward-consistent solutions found (best first)."""
    def track(
        self,
        targets_m: _ArrayLike,
        payload_kg: Union[float, _ArrayLike] = 0.0,
        base_angle_deg: Optional[float] = None,
        *,
        target_angles_rad: Optional[_ArrayLike] = None,
    ) -> TrackResult:
        """Tracks an (m, 2) array of tip targets, m, each point solved from the previous
        one (``ancf track``'s state machine), the whole batch in Rust without the GIL.
        ``payload_kg``: one mass or one per point (default 0). Unreachable points and
        branch jumps are reported in ``status``, not raised."""
    def tracker(self, base_angle_deg: Optional[float] = None) -> Tracker:
        """A Tracker whose ``track`` continues across calls."""
    def actuation_jacobian(
        self,
        pressures_kpa: Optional[_ArrayLike] = None,
        torques_n_m: Optional[_ArrayLike] = None,
        payload_kg: float = 0.0,
        base_angle_deg: Optional[float] = None,
    ) -> ActuationJacobian:
        """The actuation Jacobian at the forward equilibrium of these pressures or torques."""
    @overload
    def workspace(
        self,
        payload_kg: float = 0.0,
        base_angle_deg: Optional[float] = None,
        samples: int = 20000,
        seed: int = 1,
        estimator: Literal["cells", "points"] = "cells",
        cell_mm: Optional[float] = None,
        threads: Optional[int] = None,
        *,
        warm_start: bool = False,
        return_samples: bool = False,
    ) -> WorkspaceResult: ...
    @overload
    def workspace(
        self,
        payload_kg: _ArrayLike,
        base_angle_deg: Optional[float] = None,
        samples: int = 20000,
        seed: int = 1,
        estimator: Literal["cells", "points"] = "cells",
        cell_mm: Optional[float] = None,
        threads: Optional[int] = None,
        *,
        warm_start: bool = False,
        return_samples: bool = False,
    ) -> list[WorkspaceResult]:
        """Monte Carlo workspace, as ``ancf workspace``: ``samples`` signed pressures per
        payload, uniform over each section's range (from ``seed``; the same numbers on any
        machine and thread count), each solved cold, and the area (m²) and boundary (m) of
        the reachable tips estimated. ``payload_kg``: one mass, kg (a WorkspaceResult) or a
        sequence (a list; ``reduction_pct`` relative to the first). ``estimator``: "cells"
        (linearised tip images of each sample's pressure cell; default) or "points" (the
        grid cell of each tip). ``cell_mm``: grid cell, mm (default L/300 with "cells",
        0.2 L / N^(1/3) with "points"). ``threads``: default all cores. ``warm_start``:
        faster, not the CLI's default. ``return_samples``: also keep every sample's tip
        (n, 2) and pressures (n, S). The GIL is released; Ctrl-C raises KeyboardInterrupt.
        Bad input raises ValueError."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class SpatialRobot:
    """A spatial robot (``dimensions = 3``: chambers around each section's axis, bending in
    3-D and twisting), from ``Robot.from_toml``. Immutable."""

    @staticmethod
    def from_toml(path: Union[str, os.PathLike[str]]) -> SpatialRobot:
        """Reads a spatial robot file. ValueError for a bad file, OSError if unreadable."""
    @property
    def dimensions(self) -> int:
        """3."""
    @property
    def sections(self) -> int:
        """Number of sections."""
    @property
    def chambers(self) -> int:
        """Chambers over all sections (the length of ``pressures_kpa``)."""
    @property
    def length_m(self) -> float:
        """Length from the clamp to the tip, m."""
    @property
    def max_pressures_kpa(self) -> _F64:
        """Pressure limit of each chamber, kPa, shape (chambers,)."""
    def forward(self, pressures_kpa: _ArrayLike, payload_kg: float = 0.0) -> SpatialForwardResult:
        """The equilibrium under one pressure per chamber, section by section (kPa, ≥ 0, at
        most the limit), with ``payload_kg`` at the tip. ValueError for bad input,
        ConvergenceError without an equilibrium."""
    def inverse(self, target_m: _ArrayLike, payload_kg: float = 0.0) -> SpatialInverseResult:
        """The least-pressure (``Σ (p/p_max)²``) chamber pressures that put the tip at
        ``target_m`` (x, y, z, m). ValueError for bad input, UnreachableError out of reach,
        ConvergenceError if the solve fails."""
    def track(self, targets_m: _ArrayLike, payload_kg: float = 0.0) -> SpatialTrackResult:
        """Tracks (m, 3) tip targets in m in order, warm-started point to point; unreachable
        points are NaN rows with their status, a point reached by a jump from the previous
        one is "branch-jump" (pressures given). ValueError for bad input."""
    def replay(
        self, pressures_kpa: _ArrayLike, payload_kg: float | _ArrayLike = 0.0
    ) -> SpatialReplayResult:
        """Replays (m, chambers) pressures in kPa in order, warm-started row to row (a row of
        NaN only is skipped); ``payload_kg`` one mass or one per row. Every row is checked
        first: ValueError for bad input (a negative pressure, one above its limit)."""

@final
class SpatialInverseResult:
    """The answer of ``SpatialRobot.inverse``."""

    @property
    def pressures_kpa(self) -> _F64:
        """One pressure per chamber, kPa, shape (chambers,)."""
    @property
    def tip_m(self) -> _F64:
        """Tip reached, m, shape (3,)."""
    @property
    def target_m(self) -> _F64:
        """The target, m, shape (3,)."""
    @property
    def distance_m(self) -> float:
        """Tip-to-target distance, m."""
    @property
    def forward_solves(self) -> int:
        """Forward solves taken."""
    def to_dict(self) -> dict[str, Any]:
        """The keys of ``ancf inverse --json``."""

@final
class SpatialTrackResult:
    """The answer of ``SpatialRobot.track`` (NaN rows where a point was not reached)."""

    @property
    def pressures_kpa(self) -> _F64:
        """Pressures per point, kPa, shape (m, chambers)."""
    @property
    def tip_m(self) -> _F64:
        """Tip reached per point, m, shape (m, 3)."""
    @property
    def targets_m(self) -> _F64:
        """The targets, m, shape (m, 3)."""
    @property
    def status(self) -> list[str]:
        """Per point: "ok", "branch-jump" (reached by a jump from the previous point
        reached: the arm would jump there), "unreachable" or "failed"."""
    @property
    def reachable(self) -> npt.NDArray[np.bool_]:
        """Whether each point was reached (branch jumps too), shape (m,)."""
    @property
    def distance_m(self) -> _F64:
        """Tip-to-target distance per point, m, shape (m,)."""
    @property
    def unreachable(self) -> int:
        """Points not reached."""
    @property
    def branch_jumps(self) -> int:
        """Points with status "branch-jump"."""
    @property
    def reasons(self) -> list[Optional[str]]:
        """Why each point is not "ok" (one line), None where it is."""
    def to_dict(self) -> dict[str, Any]:
        """``points`` and ``summary``: the keys of ``ancf track --json``."""
    def __len__(self) -> int: ...

@final
class SpatialReplayResult:
    """The answer of ``SpatialRobot.replay`` (NaN rows where nothing was solved)."""

    @property
    def tip_m(self) -> _F64:
        """Replayed tip per row, m, shape (m, 3)."""
    @property
    def tip_quaternion(self) -> _F64:
        """Replayed tip orientation per row, (w, x, y, z), shape (m, 4)."""
    @property
    def stable(self) -> npt.NDArray[np.bool_]:
        """Whether each row's equilibrium is stable (full spatial tangent), shape (m,)."""
    @property
    def status(self) -> list[str]:
        """Per row: "ok", "unstable: …", "skipped: …" or "failed: …"."""
    @property
    def ok(self) -> npt.NDArray[np.bool_]:
        """Whether each row was solved onto a stable equilibrium, shape (m,)."""
    @property
    def unstable(self) -> int:
        """Rows solved onto an unstable equilibrium."""
    def to_dict(self) -> dict[str, Any]:
        """``points`` and ``summary``: the keys of ``ancf replay --json``."""
    def __len__(self) -> int: ...

@final
class SpatialForwardResult:
    """The equilibrium of a spatial forward solve."""

    @property
    def tip_m(self) -> _F64:
        """Tip position (x, y, z), m, shape (3,)."""
    @property
    def tip_quaternion(self) -> _F64:
        """Tip orientation (w, x, y, z), w ≥ 0, shape (4,)."""
    @property
    def tip_rotation(self) -> _F64:
        """Tip rotation matrix, shape (3, 3); columns d₁, d₂, d₃ (tangent)."""
    @property
    def backbone_m(self) -> _F64:
        """Backbone points (x, y, z), m, clamp first, shape (n, 3)."""
    @property
    def pressures_kpa(self) -> _F64:
        """The pressures given, kPa, shape (chambers,)."""
    @property
    def payload_kg(self) -> float:
        """Payload, kg."""
    @property
    def stable(self) -> bool:
        """Whether the full spatial tangent is positive definite."""
    @property
    def negative_pivots(self) -> int:
        """Unstable modes."""
    @property
    def iterations(self) -> int:
        """Newton iterations, all load steps."""
    @property
    def residual_n_m(self) -> float:
        """Largest generalised force left, N·m."""
    def to_dict(self) -> dict[str, Any]:
        """The keys of ``ancf forward --json`` on a spatial robot."""

@final
class ForwardResult:
    """The equilibrium of a forward solve (arrays made on first access, then kept)."""

    @property
    def tip_m(self) -> _F64:
        """Tip position (x, y), m, shape (2,)."""
    @property
    def tip_angle_rad(self) -> float:
        """Tip direction atan2(y', x'), rad, in (−π, π]."""
    @property
    def nodes(self) -> _F64:
        """Node coordinates [x, y, x', y'] (m, m, 1, 1), base first, shape (n, 4)."""
    @property
    def plates_m(self) -> _F64:
        """Each section's end plate, m, shape (sections, 2, 2): [[x_start, y_start], [x_end, y_end]] (zero-length plates included)."""
    @property
    def torques_n_m(self) -> _F64:
        """Section torques, N·m, shape (S,)."""
    @property
    def pressures_kpa(self) -> Optional[_F64]:
        """The signed pressures given, kPa, shape (S,); None if torques were given."""
    @property
    def payload_kg(self) -> float: ...
    @property
    def base_angle_deg(self) -> float: ...
    @property
    def iterations(self) -> int:
        """Newton iterations, all stages."""
    @property
    def residual(self) -> float:
        """Infinity norm of the energy gradient at the free nodes, N or N·m."""
    @property
    def stable(self) -> bool:
        """Whether the tangent is positive definite there."""
    @property
    def snap_throughs(self) -> int:
        """Limit points the load path snapped through (0: continuous)."""
    @property
    def solve_time_s(self) -> float:
        """Time of the Rust solve alone, s."""
    def to_dict(self) -> dict[str, Any]:
        """The keys and values of ``ancf forward --json``."""
    def actuation_jacobian(self) -> ActuationJacobian:
        """The actuation Jacobian at this equilibrium."""

@final
class InverseResult:
    """An inverse solution: signed pressures, torques and the equilibrium they give."""

    @property
    def pressures_kpa(self) -> _F64:
        """Signed pressures, kPa, shape (S,)."""
    @property
    def torques_n_m(self) -> _F64:
        """Section torques, N·m, shape (S,)."""
    @property
    def nodes(self) -> _F64:
        """Node coordinates [x, y, x', y'], base first, shape (n, 4)."""
    @property
    def tip_m(self) -> _F64:
        """Tip position reached, m, shape (2,)."""
    @property
    def tip_angle_rad(self) -> float: ...
    @property
    def payload_kg(self) -> float: ...
    @property
    def base_angle_deg(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def residual(self) -> float: ...
    @property
    def stable(self) -> bool: ...
    @property
    def solve_time_s(self) -> float:
        """Time of the Rust solve alone, s (atlas builds excluded)."""
    def to_dict(self) -> dict[str, Any]:
        """The keys of ``ancf inverse --json`` on a planar robot (these attributes)."""
    def actuation_jacobian(self) -> ActuationJacobian: ...

@final
class TrackResult:
    """A tracked trajectory of m points."""

    @property
    def pressures_kpa(self) -> _F64:
        """Signed pressures, kPa, shape (m, S); NaN rows where unreachable."""
    @property
    def torques_n_m(self) -> _F64:
        """Section torques, N·m, shape (m, S); NaN rows where unreachable."""
    @property
    def tip_m(self) -> _F64:
        """Tip positions reached, m, shape (m, 2); NaN rows where unreachable."""
    @property
    def tip_angle_rad(self) -> _F64:
        """Tip directions reached, rad, shape (m,)."""
    @property
    def targets_m(self) -> _F64:
        """The targets, m, shape (m, 2)."""
    @property
    def target_angles_rad(self) -> Optional[_F64]:
        """The target tip angles, rad, shape (m,) (3 sections), else None."""
    @property
    def payload_kg(self) -> _F64:
        """Payload per point, kg, shape (m,)."""
    @property
    def iterations(self) -> npt.NDArray[np.int64]:
        """Newton iterations per point, shape (m,); −1 where unreachable."""
    @property
    def status(self) -> list[str]:
        """Per point: "ok", "branch-jump" or "unreachable: <reason>" (as ``ancf track``)."""
    @property
    def reachable(self) -> npt.NDArray[np.bool_]:
        """Whether each point was reached, shape (m,)."""
    @property
    def solve_times_s(self) -> _F64:
        """Solve time per point in Rust, s, shape (m,)."""
    @property
    def solve_time_s(self) -> float:
        """Wall time of the batch in Rust, s (atlas builds included)."""
    def solution(self, i: int) -> Optional[InverseResult]:
        """The solution of point i, or None if unreachable."""
    def summary(self) -> dict[str, Any]:
        """{"points", "ok", "branch_jumps", "unreachable", "max_abs_pressure_kpa"}."""
    def __len__(self) -> int: ...

@final
class Tracker:
    """Tracks a trajectory in pieces: each ``track`` continues from the previous point."""

    def track(
        self,
        targets_m: _ArrayLike,
        payload_kg: Union[float, _ArrayLike] = 0.0,
        *,
        target_angles_rad: Optional[_ArrayLike] = None,
    ) -> TrackResult: ...
    def reset(self) -> None:
        """Forgets the previous point (the next is solved cold)."""
    @property
    def last(self) -> Optional[InverseResult]:
        """The solution of the last point tracked, or None."""
    @property
    def robot(self) -> Robot: ...

@final
class ActuationJacobian:
    """J_M = −K⁻¹ ∂R/∂M at an equilibrium (paper eq. 33)."""

    @property
    def tip_per_n_m(self) -> _F64:
        """Tip x, y (m) and angle (rad) per N·m of each torque, shape (3, S)."""
    @property
    def tip_per_kpa(self) -> _F64:
        """Tip x, y (m) and angle (rad) per kPa of each signed pressure, shape (3, S)."""
    @property
    def nodes_per_n_m(self) -> _F64:
        """∂q_k/∂M_i, shape (n, 4, S) (base rows zero)."""

@final
class WorkspaceResult:
    """The workspace of one payload (``Robot.workspace``)."""

    @property
    def payload_kg(self) -> float:
        """Payload at the tip, kg."""
    @property
    def area_m2(self) -> float:
        """Reachable area, m² (marked plus enclosed grid cells)."""
    @property
    def reduction_pct(self) -> float:
        """Area reduction relative to the first payload of the call, % (0 for it)."""
    @property
    def samples(self) -> int:
        """Samples solved."""
    @property
    def failed(self) -> int:
        """Samples that reached no stable equilibrium."""
    @property
    def reached(self) -> int:
        """Samples that reached a stable equilibrium."""
    @property
    def unstable(self) -> int:
        """Of ``failed``, those whose equilibrium was unstable."""
    @property
    def snapped(self) -> int:
        """Of ``reached``, those whose load path snapped through."""
    @property
    def iterations(self) -> int:
        """Newton iterations, all samples."""
    @property
    def threads(self) -> int:
        """Worker threads used (the numbers do not depend on it)."""
    @property
    def seed(self) -> int: ...
    @property
    def base_angle_deg(self) -> float: ...
    @property
    def robot(self) -> Robot:
        """The robot sampled (base angle applied)."""
    @property
    def cell_m(self) -> float:
        """Grid cell of the area estimate, m."""
    @property
    def occupied_cells(self) -> int: ...
    @property
    def filled_cells(self) -> int:
        """Empty cells counted because they are enclosed."""
    @property
    def patches(self) -> int:
        """Edge-connected patches of counted cells (1: connected)."""
    @property
    def off_grid(self) -> int:
        """Reached tips off the grid (not counted; 0 for a sound model)."""
    @property
    def estimator(self) -> str:
        """The estimator and sampling in words (``estimator`` of ``ancf workspace --json``)."""
    @property
    def boundary_m(self) -> _F64:
        """Outer boundary, counter-clockwise, m, shape (k, 2) (closed implicitly)."""
    @property
    def tips_m(self) -> Optional[_F64]:
        """Every sample's tip, m, shape (n, 2), NaN rows where not reached; None unless
        ``return_samples=True``."""
    @property
    def pressures_kpa(self) -> Optional[_F64]:
        """Every sample's signed pressures, kPa, shape (n, S); None unless
        ``return_samples=True``."""
    @property
    def solve_time_s(self) -> float:
        """Wall time of this payload's sampling and estimate, s."""
    def to_dict(self) -> dict[str, Any]:
        """This payload's entry of ``results`` in ``ancf workspace --json``: {"payload_kg",
        "area_m2", "reduction_pct", "samples", "failed", "boundary_m"}."""

@final
class FlexuralResult:
    """EI from static loading tests (``identify_flexural``)."""

    @property
    def ei_n_m2(self) -> float:
        """The identified flexural rigidity, N·m²."""
    @property
    def residual_m(self) -> float:
        """RMS of the deflection residuals (model − measured), m."""
    @property
    def max_residual_m(self) -> float:
        """Largest |residual|, m."""
    @property
    def std_error_n_m2(self) -> Optional[float]:
        """Standard error of EI, N·m²; None for a single test."""
    @property
    def ci95_n_m2(self) -> Optional[tuple[float, float]]:
        """95 % confidence interval of EI, N·m²; None for a single test."""
    @property
    def ei_per_mm_n_m2(self) -> float:
        """EI change per 1 mm of deflection error common to all tests, N·m²."""
    @property
    def n_tests(self) -> int: ...
    @property
    def tip_mass_kg(self) -> _F64:
        """Tip mass per test, kg, shape (n,)."""
    @property
    def deflection_m(self) -> _F64:
        """Measured deflection per test, m, shape (n,)."""
    @property
    def model_deflection_m(self) -> _F64:
        """Model deflection per test at the identified EI, m, shape (n,)."""
    @property
    def residuals_m(self) -> _F64:
        """Model − measured per test, m, shape (n,)."""
    @property
    def length_m(self) -> float: ...
    @property
    def linear_density_kg_m(self) -> float: ...
    @property
    def elements(self) -> int: ...
    @property
    def ea_n(self) -> Optional[float]:
        """Axial rigidity given, N; None for the default rule."""
    @property
    def gravity_m_s2(self) -> float: ...
    @property
    def solves(self) -> int:
        """Forward solves spent."""
    @property
    def solve_time_s(self) -> float: ...
    def to_dict(self) -> dict[str, Any]:
        """The keys and values of ``ancf identify flexural --json``."""
    def toml_section(self, chamber_coefficients_m3: Optional[_ArrayLike] = None) -> str:
        """A ``[[section]]`` table for a robot file (``--toml``); 1 or 2 coefficients, m³,
        or the paper's as a marked placeholder."""

@final
class ChambersResult:
    """Chamber coefficients from bending tests (``identify_chambers``); k chambers fitted
    (chamber 1 first), n tests."""

    @property
    def chamber_coefficients_m3(self) -> _F64:
        """S_j through the origin, m³, shape (k,)."""
    @property
    def chamber_quadratic_m3_per_kpa(self) -> _F64:
        """Q_j, m³/kPa, shape (k,) (0 below degree 2): the robot-file key."""
    @property
    def chamber_cubic_m3_per_kpa2(self) -> _F64:
        """C_j, m³/kPa², shape (k,) (0 below degree 3): the robot-file key."""
    @property
    def degree(self) -> int:
        """Degree of the fitted chamber curves (1: S alone)."""
    @property
    def chambers(self) -> _I64:
        """The chambers fitted, shape (k,)."""
    @property
    def r_squared(self) -> _F64:
        """Uncentred R² per chamber, shape (k,)."""
    @property
    def std_error_m3(self) -> _F64:
        """Standard error of S_j, m³, shape (k,)."""
    @property
    def ci95_m3(self) -> _F64:
        """95 % confidence interval of S_j, m³, shape (k, 2)."""
    @property
    def points(self) -> _I64:
        """Tests per chamber, shape (k,)."""
    @property
    def rms_residual_deg(self) -> _F64:
        """RMS angle residual per chamber, degrees, shape (k,)."""
    @property
    def max_residual_deg(self) -> _F64:
        """Largest |angle residual| per chamber, degrees, shape (k,)."""
    @property
    def rms_residual_n_m(self) -> _F64:
        """RMS torque residual per chamber, N·m, shape (k,)."""
    @property
    def intercept_n_m(self) -> _F64:
        """Intercept of the diagnostic fit M = M0 + S P, N·m, shape (k,) (NaN if none)."""
    @property
    def with_intercept(self) -> list[Optional[dict[str, Any]]]:
        """The diagnostic fit per chamber (slope_m3, intercept_n_m, r_squared,
        slope_std_error_m3, intercept_std_error_n_m), or None."""
    @property
    def chamber(self) -> _I64:
        """Chamber per test, shape (n,)."""
    @property
    def pressure_kpa(self) -> _F64:
        """Gauge pressure per test, kPa, shape (n,)."""
    @property
    def angle_deg(self) -> _F64:
        """Measured bending angle per test, degrees, shape (n,)."""
    @property
    def fitted_angle_deg(self) -> _F64:
        """Fitted bending angle per test, degrees, shape (n,)."""
    @property
    def residuals_deg(self) -> _F64:
        """Measured − fitted angle per test, degrees, shape (n,)."""
    @property
    def ei_n_m2(self) -> float: ...
    @property
    def length_m(self) -> float: ...
    def to_dict(self) -> dict[str, Any]:
        """The keys and values of ``ancf identify chambers --json``."""
    def toml_section(
        self,
        linear_density_kg_m: Optional[float] = None,
        elements: int = 4,
        max_pressure_kpa: float = 200.0,
    ) -> str:
        """A ``[[section]]`` table for a robot file (``--toml``)."""

def identify_flexural(
    length_m: float,
    linear_density_kg_m: float,
    tip_mass_kg: Union[float, _ArrayLike],
    deflection_m: Union[float, _ArrayLike],
    elements: int = 4,
    ea_n: Optional[float] = None,
    *,
    gravity_m_s2: float = 9.81,
    units_checked: bool = False,
) -> FlexuralResult:
    """EI (N·m²) of a section clamped horizontally, from its own weight (kg/m), tip masses
    (kg) and measured vertical tip deflections (m, negative downwards): one test (numbers)
    or least squares over several (equal-length sequences), with the robot's ANCF model of
    ``elements`` elements (as ``ancf identify flexural``). ValueError for bad data;
    ``units_checked=True`` skips the unit heuristics (millimetres, grams)."""

def identify_chambers(
    ei_n_m2: float,
    length_m: float,
    chamber: _ArrayLike,
    pressure_kpa: _ArrayLike,
    angle_deg: _ArrayLike,
    *,
    torque_from: str = "arc",
    elements: int = 4,
    ea_n: float | None = None,
    degree: int = 1,
    units_checked: bool = False,
) -> ChambersResult:
    """Chamber coefficients S_j (m³) from horizontal bending tests of a section of known EI
    (N·m²) and length (m): per test the chamber (1 or 2), gauge pressure (kPa) and total
    bending angle (degrees, counter-clockwise positive); M = EI θ / L fitted as S_j P
    through the origin (as ``ancf identify chambers``); ``degree`` 2 or 3 fits
    M = 1000·p·(S + Q·p + C·p²) (keys chamber_quadratic_m3_per_kpa,
    chamber_cubic_m3_per_kpa2). ValueError for bad data; ``units_checked=True`` skips the
    unit heuristics (pascals, megapascals, radians), e.g. for real 1–3° bends."""

@final
class CalibrationResult:
    """The result of ``calibrate``: the fields of ``ancf calibrate --json`` as attributes,
    and the fitted robot as ``robot`` (the start robot's description is ``robot_label``)."""
    @property
    def robot(self) -> Robot:
        """The fitted robot (the mocap frame is not part of it)."""
    @property
    def robot_label(self) -> str: ...
    @property
    def data(self) -> str: ...
    @property
    def fit(self) -> list[str]: ...
    @property
    def loss(self) -> str:
        """"l2" or "huber"."""
    @property
    def rows(self) -> int: ...
    @property
    def fitted_poses(self) -> int: ...
    @property
    def parameters(self) -> list[dict[str, Any]]:
        """Per parameter: name (e.g. "section1.ei_n_m2", "frame.x_m"), unit, start, value,
        std_error, ci95 ([low, high]; None where the data do not determine it; for a
        parameter fitted as a logarithm the log-space interval mapped back: asymmetric)."""
    @property
    def frame(self) -> dict[str, float]:
        """{"x_m", "y_m", "angle_deg"} of the mocap frame (zero unless fitted)."""
    @property
    def correlation(self) -> _F64:
        """Correlation matrix of the parameters, (p, p); NaN where undetermined."""
    @property
    def condition_number(self) -> float: ...
    @property
    def residual_std_m(self) -> float:
        """Residual standard deviation per coordinate, m."""
    @property
    def dof(self) -> int: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def start_residuals(self) -> dict[str, Any]: ...
    @property
    def residuals(self) -> dict[str, Any]:
        """{"poses", "rms_m", "max_m", "markers": [{"marker", "count", "rms_m", "max_m",
        "worst": [{"line", "residual_m"}]}]}."""
    @property
    def holdout(self) -> Optional[dict[str, Any]]:
        """{"lines", "fitted", "start"} of the held-out poses, or None."""
    @property
    def left_out(self) -> list[dict[str, Any]]:
        """[{"line", "reason"}] of the poses left out."""
    @property
    def unused_columns(self) -> list[str]: ...
    @property
    def solver(self) -> dict[str, Any]: ...
    def robot_toml(self) -> str:
        """The fitted robot as a robot file (keys at their defaults left out)."""
    def to_dict(self) -> dict[str, Any]:
        """The keys and values of ``ancf calibrate --json``."""

def calibrate(
    robot: Robot,
    data: Union[str, os.PathLike[str], Mapping[str, _ArrayLike]],
    fit: Union[str, Sequence[str]],
    *,
    markers: Union[None, str, os.PathLike[str], Mapping[str, Mapping[str, float]]] = None,
    holdout: Optional[float] = None,
    seed: int = 1,
    loss: Literal["l2", "huber"] = "l2",
    units_checked: bool = False,
    threads: Optional[int] = None,
) -> CalibrationResult:
    """Fits the model's parameters ("ei", "chambers", "density", "base-angle", "frame",
    "plates", "chamber-curves", "ei-pressure") to measured static poses, as ``ancf calibrate``: ``data`` a poses CSV path or a dict of
    equal-length columns with the CSV's names (p1_kpa.., payload_kg, base_angle_deg,
    tip_x_m, tip_y_m, s1_x_m, ...; NaN/None a lost marker); marker offsets in m; ``holdout``
    a fraction of rows kept out of the fit. ValueError for bad data (naming the line)."""

@final
class RigInfo:
    """What the board reported in the handshake, and the limits the host enforces."""
    @property
    def firmware(self) -> str:
        """Firmware version, "major.minor.patch"."""
    @property
    def protocol_version(self) -> int: ...
    @property
    def sections(self) -> int:
        """Sections (regulators) the board drives."""
    @property
    def max_kpa(self) -> float:
        """The board's own pressure limit, kPa."""
    @property
    def watchdog_ms(self) -> int:
        """The link watchdog time in force, ms."""
    @property
    def limits_kpa(self) -> _F64:
        """The limit enforced on the host per section, kPa (lower of robot and board), (S,)."""
    @property
    def link(self) -> str:
        """The port, or "simulated device"."""
    @property
    def faults_before(self) -> list[str]:
        """Sticky faults from before this session (e.g. "watchdog-vented"), by name."""

@final
class RigStatus:
    """The board's status, as it reported it."""
    @property
    def targets_kpa(self) -> _F64:
        """Signed targets the board holds, kPa (+ chamber 1, − chamber 2), (S,)."""
    @property
    def outputs_kpa(self) -> _F64:
        """Regulator setpoints now, kPa (unsigned), (S,)."""
    @property
    def armed(self) -> bool:
        """In a session (false after the board's watchdog tripped or a reset)."""
    @property
    def vented(self) -> bool:
        """Every target is zero."""
    @property
    def watchdog_trips(self) -> int:
        """Link watchdog trips since the board powered up."""
    @property
    def bad_frames(self) -> int: ...
    @property
    def faults(self) -> list[str]:
        """Sticky faults since the handshake, by name."""

@final
class Rig:
    """The regulator board, live. A Rust thread sends a heartbeat whenever nothing was sent
    for a quarter of the watchdog time, so the board stays armed however slowly Python
    calls. A board that stops answering is detected within ``detection_bound_s`` (heartbeat
    period + reply timeout × attempts: 0.725 s with a 500 ms watchdog) even with no call
    under way; the rig then tries to vent and every later call raises RigError. ``close()``,
    leaving a ``with`` block and garbage collection vent. Pressures above the robot's or the
    board's limit raise ValueError and nothing is sent. Every I/O call releases the GIL."""
    @staticmethod
    def open(
        port: str,
        robot: Optional[Robot] = None,
        baud: int = 115200,
        watchdog_ms: int = 500,
        boot_wait_ms: int = 2000,
        reply_timeout_ms: int = 200,
    ) -> Rig:
        """Opens the serial port, waits ``boot_wait_ms`` for an Arduino bootloader (0 for a
        board that does not reset), handshakes (which vents and arms the board) and starts
        the heartbeat; each request waits ``reply_timeout_ms`` (3 attempts). ``robot``: the
        limits checked on the host (the built-in robot if None); it must have the board's
        section count."""
    @staticmethod
    def mock(robot: Optional[Robot] = None, faults: Optional[str] = None) -> Rig:
        """The built-in board model on the wall clock (its 500 ms watchdog really trips).
        Testing hook: ``faults`` as ``ancf device --mock-faults``, e.g. "hang-at=5"."""
    @property
    def info(self) -> RigInfo: ...
    @property
    def detection_bound_s(self) -> float:
        """Longest time, s, from the board's last answer to the rig knowing it failed."""
    @property
    def heartbeat_period_s(self) -> float: ...
    @property
    def failed(self) -> bool:
        """The rig has failed (no I/O): the next call raises RigError."""
    def set_pressures(self, kpa: Sequence[float]) -> _F64:
        """Sets each section's signed pressure, kPa; returns the accepted targets, kPa."""
    def vent(self) -> None:
        """Every setpoint to zero; the session and the heartbeat go on."""
    def status(self) -> RigStatus: ...
    def close(self) -> None:
        """Vents, stops the heartbeat, ends the session; RigError if the rig had failed."""
    def mock_board_status(self) -> RigStatus:
        """Rig.mock only: the simulated board's own status, read on the board (also after
        close or Ctrl-C); RigError for a real port."""
    def __enter__(self) -> Rig: ...
    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> bool: ...

@final
class Controller:
    """Live targets with model-based feedback (the controller of ``ancf follow``).

    ``target(xy)`` solves a new target warm from the last (the tracker of ``Robot.track``:
    without feedback the pressures are its own) and returns the pressures to command, kPa.
    ``measured(tip_m)`` takes a measured tip, m, steps an integral target offset by
    ``gain`` × the error and solves again from the current equilibrium (a damped step
    through the actuation Jacobian); a correction that would pass a pressure limit is held
    (anti-windup). Stable while gain × (real/model responsiveness) < 2 with fresh
    measurements, < 1 with one measurement interval of latency; ``gain=None`` is
    feedforward only."""

    def __init__(self, robot: Optional[Robot] = None, gain: Optional[float] = 0.5) -> None: ...
    def target(
        self,
        target_m: _ArrayLike,
        payload_kg: float = 0.0,
        *,
        target_angle_rad: Optional[float] = None,
    ) -> _F64:
        """Pressures for a new target, kPa (S,); an unreachable target holds the last ones
        (``status`` says so), or raises UnreachableError with none to hold."""
    def measured(self, tip_m: _ArrayLike) -> Optional[_F64]:
        """One feedback step from a measured tip, m; the pressures to command now, kPa."""
    @property
    def pressures_kpa(self) -> Optional[_F64]:
        """The pressures to command now, kPa (S,), or None before a reachable target."""
    @property
    def offset_m(self) -> _F64:
        """The integral offset added to the targets, m (2,)."""
    @property
    def status(self) -> str:
        """The last target's status: ok, branch-jump or unreachable: …"""
    @property
    def last_correction(self) -> Literal["applied", "held", "idle"]: ...
    @property
    def corrections(self) -> int: ...
    @property
    def corrections_held(self) -> int: ...
    @property
    def gain(self) -> Optional[float]: ...
    @property
    def robot(self) -> Robot: ...
