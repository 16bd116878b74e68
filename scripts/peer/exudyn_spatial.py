"""The spatial peer measurement (issue 14, part 6): Exudyn's 3-D geometrically exact beam on
the spatial reference cases.

Reads the cases (written by `cargo run --release -p ancf-suite --example spatial_peer --
--write-cases`, so both sides solve exactly the same rods) and writes, per configuration,
element count and case, the tip position and the median wall time of one static solve.

Run through `scripts/peer/exudyn-spatial.sh`, which makes the venv; by hand:
    python scripts/peer/exudyn_spatial.py target/peer/spatial-cases.json out.json

Element: `ObjectBeamGeometricallyExact` (two rigid-body nodes, interpolated on SE(3), with
torsion), on `NodeRigidBodyEP` (Euler-parameter) nodes. Exudyn's 3-D elements have no
reference-curvature parameter (`ObjectANCFCable2D`'s `physicsReferenceCurvature` exists
only in 2-D; `ObjectANCFCable` has only `physicsReferenceAxialStrain`); the geometrically
exact beam's strains are measured from its *reference configuration* instead, so:
- A section's actuation moment M (body frame d1, d2, d3) is a preferred curvature
  u0 = K^-1 M, K = diag(EI, EI, GJ), given as the stress-free reference configuration: the
  nodes' reference poses lie on the weightless shape of constant body curvature u0 (arcs or
  helices, exact on SE(3)), which is the same energy, EI/2 |u - u0|^2 +
  GJ/2 (u3 - u03)^2, as our preferred curvature `m = R K (u - u0)`.
- Frames: Exudyn's beam axis is its local x, the cross section local y, z; ours is d3 with
  d1, d2 across, so Exudyn's node rotation is [d3, d1, d2] (right-handed, same section).
- Section stiffness diag(EA, GA, GA, GJ, EI, EI) with the penalties EA = GA = PENALTY * EI /
  l^2 (l the element length; the exact rod is inextensible and unshearable).
- The first node is clamped: its three displacements and Euler parameters e1..e3 are fixed
  (e0 follows from the unit-norm constraint), as in Exudyn's own curved-beam example.
- Gravity is `LoadMassProportional` on every element, the payload and tip force one
  `LoadForceVector` at the last node, the tip moment one `LoadTorqueVector` (global,
  dead), all ramped over LOAD_STEPS static load steps from the reference configuration.

Configurations: "ge" (the above). `ObjectANCFCable` (3-D cable, position + slope nodes) is
not run: it has no torsion, no rotational coordinate for an end moment, and no reference
curvature, so it can model none of the groups (a, b: end moments; c, d: gravity twisting a
pre-curved arm). `ObjectANCFBeam` is marked in Exudyn itself "requires further development
and tests" and is not used either.
"""

import json
import math
import statistics
import sys
import time

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (
    LoadForceVector,
    LoadMassProportional,
    LoadTorqueVector,
    MarkerBodyMass,
    MarkerNodeCoordinate,
    MarkerNodePosition,
    MarkerNodeRigid,
    NodePointGround,
    NodeRigidBodyEP,
    ObjectBeamGeometricallyExact,
    ObjectConnectorCoordinate,
)
from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters

ELEMENTS = [2, 4, 8]
PENALTY = 1e5
LOAD_STEPS = 20
REPEATS = 5
# Exudyn's rotation for a material frame R = [d1, d2, d3]: columns [d3, d1, d2].
TO_EXUDYN = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def constant_curvature_step(u, h):
    """Relative pose over a length h of constant body curvature u: (rotation, position in
    the start frame) = (exp(h [u]x), int_0^h exp(t [u]x) e3 dt), by Rodrigues."""
    k = float(np.linalg.norm(u))
    e3 = np.array([0.0, 0.0, 1.0])
    if k * h < 1e-12:
        return np.eye(3), h * e3
    a = u / k
    w = skew(a)
    rot = np.eye(3) + math.sin(k * h) * w + (1.0 - math.cos(k * h)) * (w @ w)
    along = a @ e3
    perp = e3 - along * a
    pos = along * h * a + math.sin(k * h) / k * perp + (1.0 - math.cos(k * h)) / k * np.cross(a, e3)
    return rot, pos


def reference_poses(case, elements):
    """Node poses (position, material frame R) on the weightless shape of the preferred
    curvatures, and per element its section."""
    r = np.array(case["base_position_m"], dtype=float)
    rot = np.array(case["base_rotation"], dtype=float)
    poses = [(r.copy(), rot.copy())]
    owners = []
    for s in case["sections"]:
        m = np.array(s["moment_n_m"], dtype=float)
        u = np.array([m[0] / s["ei_n_m2"], m[1] / s["ei_n_m2"], m[2] / s["gj_n_m2"]])
        h = s["length_m"] / elements
        d_rot, d_pos = constant_curvature_step(u, h)
        for _ in range(elements):
            r = r + rot @ d_pos
            rot = rot @ d_rot
            poses.append((r.copy(), rot.copy()))
            owners.append(s)
    return poses, owners


def build(case, elements):
    """The assembled system of one case; returns (SC, mbs, tip node, largest EA)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    poses, owners = reference_poses(case, elements)
    nodes = []
    for r, rot in poses:
        ep = RotationMatrix2EulerParameters(rot @ TO_EXUDYN)
        nodes.append(mbs.AddNode(NodeRigidBodyEP(referenceCoordinates=list(r) + list(ep))))
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    for c in [0, 1, 2, 4, 5, 6]:
        m = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m_ground, m]))
    g = case["gravity_m_s2"]
    has_gravity = any(x != 0.0 for x in g)
    ea_max = 0.0
    for i, s in enumerate(owners):
        l = s["length_m"] / elements
        ei, gj = s["ei_n_m2"], s["gj_n_m2"]
        ea = PENALTY * ei / (l * l)
        ea_max = max(ea_max, ea)
        section = exu.BeamSection()
        section.stiffnessMatrix = np.diag([ea, ea, ea, gj, ei, ei])
        rho = s["linear_density_kg_m"]
        # Rotary inertia only matters dynamically; a small positive one keeps the mass
        # matrix regular.
        section.inertia = np.diag([2e-9, 1e-9, 1e-9])
        section.massPerLength = rho
        obj = mbs.AddObject(
            ObjectBeamGeometricallyExact(nodeNumbers=[nodes[i], nodes[i + 1]], length=l, sectionData=section)
        )
        if has_gravity and rho > 0.0:
            mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=obj))
            mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=list(g)))
    tip = nodes[-1]
    force = np.array(case["tip_force_n"], dtype=float) + case["payload_kg"] * np.array(g, dtype=float)
    if np.any(force != 0.0):
        mt = mbs.AddMarker(MarkerNodePosition(nodeNumber=tip))
        mbs.AddLoad(LoadForceVector(markerNumber=mt, loadVector=list(force)))
    moment = np.array(case["tip_moment_n_m"], dtype=float)
    if np.any(moment != 0.0):
        mr = mbs.AddMarker(MarkerNodeRigid(nodeNumber=tip))
        mbs.AddLoad(LoadTorqueVector(markerNumber=mr, loadVector=list(moment), bodyFixed=False))
    mbs.Assemble()
    return SC, mbs, tip, ea_max


def settings(absolute_tolerance):
    """Static solver settings: load steps, tight Newton tolerances (the residual's rounding
    floor of these stiff penalty models is ~1e-14 EA), no solution file."""
    s = exu.SimulationSettings()
    s.staticSolver.numberOfLoadSteps = LOAD_STEPS
    s.staticSolver.newton.relativeTolerance = 1e-10
    s.staticSolver.newton.absoluteTolerance = absolute_tolerance
    s.staticSolver.newton.maxIterations = 50
    s.staticSolver.verboseMode = 0
    s.solutionSettings.writeSolutionToFile = False
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return s


def solve(case, elements):
    """Tip position and the median wall time of REPEATS static solves, each of a freshly
    built and assembled system (building is outside the timing); (None, time) if the solve
    fails."""
    times, tip_xyz = [], None
    for _ in range(REPEATS):
        SC, mbs, tip, ea_max = build(case, elements)
        s = settings(1e-13 * ea_max)
        t0 = time.perf_counter()
        try:
            ok = mbs.SolveStatic(s, showHints=False)
        except exu.SolverError:
            ok = False
        except RuntimeError:
            ok = False
        times.append(time.perf_counter() - t0)
        if not ok:
            return None, statistics.median(times)
        p = mbs.GetNodeOutput(tip, exu.OutputVariableType.Position)
        tip_xyz = [float(x) for x in p]
        if not all(math.isfinite(x) for x in tip_xyz):
            return None, statistics.median(times)
    return tip_xyz, statistics.median(times)


def main():
    src, out = sys.argv[1], sys.argv[2]
    global PENALTY, LOAD_STEPS
    if "--penalty" in sys.argv:
        PENALTY = float(sys.argv[sys.argv.index("--penalty") + 1])
    if "--load-steps" in sys.argv:
        LOAD_STEPS = int(sys.argv[sys.argv.index("--load-steps") + 1])
    only = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else None
    cases = json.load(open(src))["cases"]
    if only:
        cases = [c for c in cases if c["group"] in only]
    # Warm-up (imports, first allocations), not recorded.
    solve(cases[0], ELEMENTS[0])
    results = []
    for n in ELEMENTS:
        for case in cases:
            tip, t = solve(case, n)
            results.append(
                {"configuration": "ge", "elements": n, "case": case["name"], "tip_m": tip, "median_solve_s": t}
            )
            if tip is not None:
                err = math.dist(tip, case["exact_tip_m"])
                print(f"{n} el  {case['name']}: |tip - exact| = {err:.3e} m, {t * 1e3:.2f} ms", file=sys.stderr)
            else:
                print(f"{n} el  {case['name']}: failed", file=sys.stderr)
    doc = {
        "peer": f"exudyn {exu.__version__}",
        "configurations": [
            {
                "name": "ge",
                "description": "ObjectBeamGeometricallyExact on NodeRigidBodyEP nodes; actuation as the "
                f"stress-free reference shape (preferred curvature); EA = GA = {PENALTY:g} EI/l^2; "
                f"{LOAD_STEPS} static load steps; median of {REPEATS} SolveStatic calls",
            }
        ],
        "penalty": PENALTY,
        "load_steps": LOAD_STEPS,
        "repeats": REPEATS,
        "results": results,
    }
    with open(out, "w") as f:
        json.dump(doc, f, indent=1)


if __name__ == "__main__":
    main()
