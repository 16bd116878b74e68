"""Type stubs of the native module ancf._ancf (re-exported by ``ancf``).

Units are in the names: m, kg, N·m, kPa (signed pressures: + feeds chamber 1, − chamber 2),
degrees for base angles, rad for tip angles. Arrays are numpy float64 unless noted; S is the
number of sections, n the number of nodes, m the number of trajectory points. Array
arguments accept lists, tuples and any array-like numpy converts.
"""

import os
from typing import Any, Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "NODE_CAPACITY",
    "ActuationJacobian",
    "AncfError",
    "ConvergenceError",
    "ForwardResult",
    "InverseResult",
    "Robot",
    "Tracker",
    "TrackResult",
    "UnreachableError",
    "__version__",
]

__version__: str
#: Most nodes (1 + total elements) a robot may have.
NODE_CAPACITY: int

_F64 = npt.NDArray[np.float64]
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
    def from_toml(path: Union[str, os.PathLike[str]]) -> Robot:
        """Reads a TOML robot file (unknown keys are errors). OSError if unreadable."""
    @staticmethod
    def from_toml_str(text: str) -> Robot:
        """Parses the TOML text of a robot file."""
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
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...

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
