"""ancf: statics of planar pneumatic soft continuum robots (ANCF model), from a Rust core.

>>> import ancf
>>> robot = ancf.Robot.paper()
>>> f = robot.forward(pressures_kpa=[120, -80], payload_kg=0.03)
>>> f.tip_m.shape, f.nodes.shape
((2,), (9, 4))

Classes: Robot (forward, inverse, inverse_all, track, tracker, actuation_jacobian,
workspace), ForwardResult, InverseResult, TrackResult, Tracker, ActuationJacobian,
WorkspaceResult. Identification from bench tests: identify_flexural (EI, N·m²) and
identify_chambers (chamber coefficients, m³), returning FlexuralResult and ChambersResult.
Calibration from measured poses (motion capture): calibrate -> CalibrationResult.
Errors: ValueError for bad input; AncfError (a RuntimeError) and its subclasses
ConvergenceError and UnreachableError for solver outcomes, with the Rust message.
The rig: Rig.open(port) / Rig.mock() drive the regulator board live (set_pressures, vent,
status -> RigStatus, close; a with block vents), its watchdog fed by a Rust heartbeat
thread; a board that stops answering raises RigError (an AncfError) within
rig.detection_bound_s. Controller(robot, gain) follows live targets (target) and corrects
them from measured tips (measured): the feedback of `ancf follow`.
Units are in the names: m, kg, N·m, kPa, degrees (base angle), rad (tip angles).
"""

from ancf._ancf import (
    NODE_CAPACITY,
    ActuationJacobian,
    AncfError,
    CalibrationResult,
    ChambersResult,
    ConvergenceError,
    Controller,
    FlexuralResult,
    ForwardResult,
    InverseResult,
    Rig,
    RigError,
    RigInfo,
    RigStatus,
    Robot,
    SpatialForwardResult,
    SpatialInverseResult,
    SpatialReplayResult,
    SpatialRobot,
    SpatialTrackResult,
    Tracker,
    TrackResult,
    UnreachableError,
    WorkspaceResult,
    __version__,
    calibrate,
    identify_chambers,
    identify_flexural,
)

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
