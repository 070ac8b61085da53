"""The controller (its one assembler, solved with daqp and, from the same buffers, with quadprog
through qpsolvers) on the standard problem (7-DOF arm; 6 boundary planes, a 3 mm sphere as a
4x4 polyhedron, 4 RCM rows, 4 collision rows, joint and velocity limits), along a moving tip
command; and the anatomy boundary's rows on the sinus session's 327,680-triangle cavity along that
session's own trajectory (`sinus_trajectory`). One JSON line."""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from unittest import mock

import numpy as np
import pinocchio as pin

from sims.robots import ARM_HOME
from sims.urdf import iiwa_tool_urdf
from teleop.controller import (
    BoundaryPlanes,
    ConstrainedController,
    JointMotion,
    MeshBoundary,
    RemoteCenterOfMotion,
    SlaveCollision,
    StayWithinSphere,
    Targets,
    TipTracking,
)
from teleop.controller.state import CycleState
from teleop.session import load_session, run_session

SINUS = Path(__file__).resolve().parents[1] / "configs" / "sessions" / "sinus_forbidden_region.yaml"
REPLAYS = 3  # the boundary's figures are the best of these replays, each with a fresh boundary


def standard_problem(model: pin.Model, tip_frame: int) -> list:
    data = model.createData()
    pin.framesForwardKinematics(model, data, ARM_HOME)
    tip, axis = data.oMf[tip_frame].translation.copy(), data.oMf[tip_frame].rotation[:, 2].copy()
    normals = np.array([[0, 0, 1.0], [1, 0, 0.2], [-1, 0, 0.2], [0, 1, 0.2], [0, -1, 0.2], [0.5, 0.5, 1.0]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    planes = BoundaryPlanes("planes", tip - 0.004 * normals, normals)
    sphere = StayWithinSphere("sphere", tip, 0.003, latitudes=4, longitudes=4)
    rcm = RemoteCenterOfMotion("rcm", tip - 0.015 * axis, 0.0005, 0.03)
    around = np.array([[1.0, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]])
    others = [SlaveCollision("other_slave", tip + 0.02 * around, np.zeros((4, 3)), 0.005)]
    return [planes, sphere, rcm, *others]


def sinus_trajectory() -> tuple[CycleState, Callable[[], MeshBoundary], list[np.ndarray]]:
    """The sinus session's commanded q at each of its controller cycles, recorded from one run of
    the shipped file (deterministic), with its controller's state to replay them on and a maker
    of fresh boundaries like its own (the file's parameters on the phantom's mesh)."""
    config = load_session(SINUS)
    recorded: list[np.ndarray] = []
    controllers: list[ConstrainedController] = []
    step = ConstrainedController.step

    def recording_step(self: ConstrainedController, q: np.ndarray, targets: Targets):
        controllers[:] = [self]
        recorded.append(q.copy())
        return step(self, q, targets)

    with (
        tempfile.TemporaryDirectory() as folder,
        mock.patch.object(ConstrainedController, "step", recording_step),
    ):
        run_session(config, Path(folder) / "sinus.rrd")
    controller = controllers[0]
    mesh = next(c for c in controller.constraints if isinstance(c, MeshBoundary)).mesh
    spec = next(c for c in config.controller.constraints if c.kind == "phantom_boundary")
    geometry = {"vertices": mesh.vertices, "triangles": mesh.triangles}
    return controller.state, lambda: spec.resolve(geometry), recorded


def boundary_timings() -> tuple[list[list[float]], list[int], int]:
    """`rows` of a fresh boundary at each cycle of the sinus session, replayed REPLAYS times:
    the times (us) per replay, the row counts and the mesh's triangle count."""
    state, fresh, trajectory = sinus_trajectory()
    timings = []
    for _ in range(REPLAYS):
        boundary = fresh()
        times, counts = [], []
        for q in trajectory:
            state.update(q)
            start = time.perf_counter()
            rows = boundary.rows(state)
            times.append((time.perf_counter() - start) * 1e6)
            counts.append(len(rows.bound))
        timings.append(times)
    return timings, counts, len(boundary.mesh.triangles)


def main() -> None:
    model = pin.buildModelFromXML(iiwa_tool_urdf())
    tip_frame = model.getFrameId("tool_tip")
    constraints = standard_problem(model, tip_frame)
    objectives = [TipTracking(1.0, 0.1), JointMotion(0.01)]
    controller = ConstrainedController(model, tip_frame, objectives, constraints)
    controller.step(ARM_HOME, Targets())
    rows = len(controller.problem().h)
    timings: dict[str, list[float]] = {"daqp": [], "quadprog": []}
    solve = []
    for solver, times in timings.items():
        ctl = ConstrainedController(model, tip_frame, objectives, constraints, solver=solver)
        targets = Targets()  # updated in place, as the session does
        q = ARM_HOME.copy()
        for tick in range(3000):
            targets.tip[:3] = 0.01e-3 * np.array([np.cos(tick / 300), np.sin(tick / 300), -0.5])
            start = time.perf_counter()
            solution = ctl.step(q, targets)
            times.append((time.perf_counter() - start) * 1e6)
            if solver == "daqp":
                solve.append(solution.solve_us)
            q = q + solution.dq
    cycle = timings["daqp"]

    boundary_us, boundary_rows, triangles = boundary_timings()
    print(
        json.dumps(
            {
                "cycle_p50_us": round(float(np.median(cycle)), 1),
                "cycle_p99_us": round(float(np.percentile(cycle, 99)), 1),
                "solve_p50_us": round(float(np.median(solve)), 1),
                "quadprog_cycle_p50_us": round(float(np.median(timings["quadprog"])), 1),
                "rows": rows,
                "boundary_p50_us": round(min(float(np.median(us)) for us in boundary_us), 1),
                "boundary_p99_us": round(min(float(np.percentile(us, 99)) for us in boundary_us), 1),
                "boundary_triangles": triangles,
                "boundary_cycles": len(boundary_rows),
                "boundary_rows_max": max(boundary_rows),
            }
        )
    )


if __name__ == "__main__":
    main()
