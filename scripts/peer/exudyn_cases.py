"""The peer measurement: Exudyn's ANCFCable2D on the four case groups of issue 11.

Reads the cases (written by `cargo run --release --example formulations -- --write-cases`,
so both sides solve exactly the same rods) and writes, per configuration, element count and
case, the tip position and the median wall time of one static solve.

Run through `scripts/peer/exudyn.sh`, which makes the venv; by hand:
    python scripts/peer/exudyn_cases.py target/peer/cases.json target/peer/exudyn.json

Modelling choices (the same as ours unless said):
- Each section is a straight line of `n` ANCFCable2D elements; consecutive sections share a
  node (no plates in these groups). The first node is clamped in all four coordinates
  (position and slope vector = unit tangent), as our solver clamps its base node.
- The section torque pair M acts as a reference curvature kappa0 = M / EI
  (`physicsReferenceCurvature`, `strainIsRelativeToReference = 0`): the bending energy
  EI/2 (kappa - kappa0)^2 is, up to a constant, EI/2 kappa^2 - M kappa, the work of the pair.
- The nodes start on the weightless arcs of the torques (the exact solution without
  weight), as our solver does; gravity (LoadMassProportional) and the tip load
  (LoadForceVector on the last node) are ramped by the static solver's load steps.
- EA = EA_FACTOR * EI / l^2 with l the element length, the rule our model uses, so the
  comparison is element against element at the same penalty (--ea-factor changes it).
- Configurations: "best" = useReducedOrderIntegration 2 (Lobatto integration of the axial
  strain, Gauss for bending), "default" = useReducedOrderIntegration 0 (Gauss order 9 axial,
  order 5 bending).
"""

import json
import math
import statistics
import sys
import time

import exudyn as exu
from exudyn.itemInterface import (
    LoadForceVector,
    LoadMassProportional,
    MarkerBodyMass,
    MarkerNodeCoordinate,
    MarkerNodePosition,
    NodePoint2DSlope1,
    NodePointGround,
    ObjectANCFCable2D,
    ObjectConnectorCoordinate,
)

ELEMENTS = [2, 4, 8, 16]
CONFIGURATIONS = {"best": 2, "default": 0}
EA_FACTOR = 700.0
LOAD_STEPS = 10
REPEATS = 5
SHOW_HINTS = False


def arc_nodes(case, elements):
    """Node positions and unit slopes on the weightless arcs (reference curvature M/EI)."""
    theta = case["base_angle_rad"]
    x, y = 0.0, 0.0
    nodes = [(x, y, theta)]
    for s in case["sections"]:
        kappa = s["torque_n_m"] / s["ei_n_m2"]
        ds = s["length_m"] / elements
        for _ in range(elements):
            if abs(kappa) * ds < 1e-12:
                x += ds * math.cos(theta)
                y += ds * math.sin(theta)
            else:
                t1 = theta + kappa * ds
                x += (math.sin(t1) - math.sin(theta)) / kappa
                y += (math.cos(theta) - math.cos(t1)) / kappa
                theta = t1
            nodes.append((x, y, theta))
    return nodes


def build(case, elements, integration, ea_factor):
    """The system of one case; returns (SC, mbs, tip node)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = case["gravity_m_s2"]
    alpha = case["base_angle_rad"]
    arc = arc_nodes(case, elements)
    # Straight reference configuration along the base direction, initial state on the arcs.
    ca, sa = math.cos(alpha), math.sin(alpha)
    nodes = []
    s_along = 0.0
    lengths = [0.0]
    for sec in case["sections"]:
        for _ in range(elements):
            s_along += sec["length_m"] / elements
            lengths.append(s_along)
    for k, (x, y, th) in enumerate(arc):
        ref = [lengths[k] * ca, lengths[k] * sa, ca, sa]
        cur = [x, y, math.cos(th), math.sin(th)]
        nodes.append(
            mbs.AddNode(
                NodePoint2DSlope1(
                    referenceCoordinates=ref,
                    initialCoordinates=[c - r for c, r in zip(cur, ref)],
                )
            )
        )
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    for c in range(4):
        m = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[m_ground, m]))
    i = 0
    for sec in case["sections"]:
        l = sec["length_m"] / elements
        ei = sec["ei_n_m2"]
        for _ in range(elements):
            obj = mbs.AddObject(
                ObjectANCFCable2D(
                    length=l,
                    massPerLength=sec["linear_density_kg_m"],
                    bendingStiffness=ei,
                    axialStiffness=ea_factor * ei / (l * l),
                    referenceCurvature=sec["torque_n_m"] / ei,
                    strainIsRelativeToReference=0,
                    useReducedOrderIntegration=integration,
                    nodeNumbers=[nodes[i], nodes[i + 1]],
                )
            )
            if g != 0.0 and sec["linear_density_kg_m"] > 0.0:
                mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=obj))
                mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=[0, -g, 0]))
            i += 1
    tip = nodes[-1]
    fx, fy = case["tip_force_n"]
    fy -= case["payload_kg"] * g
    if fx != 0.0 or fy != 0.0:
        mt = mbs.AddMarker(MarkerNodePosition(nodeNumber=tip))
        mbs.AddLoad(LoadForceVector(markerNumber=mt, loadVector=[fx, fy, 0]))
    mbs.Assemble()
    return SC, mbs, tip


def max_ea_n(case, elements, ea_factor):
    return max(ea_factor * s["ei_n_m2"] / (s["length_m"] / elements) ** 2 for s in case["sections"])


def settings(absolute_tolerance_n):
    """Static solver settings. The residual of these stiff penalty models cannot go below
    about 1e-14 EA (rounding), so the absolute tolerance is 1e-13 of the largest EA: the
    last Newton step before it is quadratic, so positions are converged far below the
    discretisation errors measured."""
    s = exu.SimulationSettings()
    s.staticSolver.numberOfLoadSteps = LOAD_STEPS
    s.staticSolver.newton.relativeTolerance = 1e-10
    s.staticSolver.newton.absoluteTolerance = absolute_tolerance_n
    s.staticSolver.newton.maxIterations = 50
    s.staticSolver.verboseMode = 0
    # (Otherwise Exudyn writes solution/coordinatesSolution.txt into the working directory.)
    s.solutionSettings.writeSolutionToFile = False
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return s


def solve(case, elements, integration, ea_factor):
    """Tip (x, y) and the median time of one static solve (model built outside the timing)."""
    times, tip_xy = [], None
    for _ in range(REPEATS):
        SC, mbs, tip = build(case, elements, integration, ea_factor)
        s = settings(1e-13 * max_ea_n(case, elements, ea_factor))
        t0 = time.perf_counter()
        try:
            ok = mbs.SolveStatic(s, showHints=SHOW_HINTS)
        except exu.SolverError:
            ok = False
        times.append(time.perf_counter() - t0)
        if not ok:
            return None, statistics.median(times)
        p = mbs.GetNodeOutput(tip, exu.OutputVariableType.Position)
        tip_xy = [float(p[0]), float(p[1])]
    return tip_xy, statistics.median(times)


def main():
    src, out = sys.argv[1], sys.argv[2]
    ea_factor = EA_FACTOR
    if "--ea-factor" in sys.argv:
        ea_factor = float(sys.argv[sys.argv.index("--ea-factor") + 1])
    cases = json.load(open(src))["cases"]
    results = []
    for name, integration in CONFIGURATIONS.items():
        for n in ELEMENTS:
            for case in cases:
                tip, t = solve(case, n, integration, ea_factor)
                results.append(
                    {
                        "configuration": name,
                        "elements": n,
                        "case": case["name"],
                        "tip_m": tip,
                        "median_solve_s": t,
                    }
                )
            print(f"{name}, {n} elements: {len(cases)} cases", file=sys.stderr)
    doc = {
        "peer": f"exudyn {exu.__version__}",
        "element": "ANCFCable2D",
        "configurations": {
            "best": "useReducedOrderIntegration = 2 (Lobatto axial, Gauss bending), "
            "actuation as physicsReferenceCurvature",
            "default": "useReducedOrderIntegration = 0, actuation as physicsReferenceCurvature",
        },
        "ea_factor": ea_factor,
        "load_steps": LOAD_STEPS,
        "repeats": REPEATS,
        "results": results,
    }
    with open(out, "w") as f:
        json.dump(doc, f, indent=1)


if __name__ == "__main__":
    main()
