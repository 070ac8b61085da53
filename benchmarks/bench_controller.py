"""The controller (its one assembler, solved with daqp and, from the same buffers, with quadprog
through qpsolvers) on the standard problem (7-DOF arm; 6 boundary planes, a 3 mm sphere as a
4x4 polyhedron, 4 RCM rows, 4 collision rows, joint and velocity limits), along a moving tip
command; and anatomy-boundary generation on the sinus mesh. One JSON line."""

from __future__ import annotations

import json
import time

import numpy as np
import pinocchio as pin

from sims.phantoms import sinus_cavity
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

    # Boundary generation: the tool moving over the cavity floor, 20,480- and 327,680-triangle
    # meshes (the seed's model: 182,000).
    cavity = sinus_cavity(seed=0)
    controller.state.update(ARM_HOME)
    tip = controller.state.tip_position
    vertices = cavity.vertices + (tip - cavity.vertices[np.argmin(cavity.vertices[:, 2])] + [0, 0, 0.0015])
    boundary = MeshBoundary("sinus", vertices, cavity.triangles, shaft_length=0.03)
    boundary_us = []
    q = ARM_HOME.copy()
    for tick in range(1000):
        q = q + 2e-5 * np.array([np.sin(tick / 100), 0.5, np.cos(tick / 100), -0.5, 0.3, 0.2, 0.0])
        controller.state.update(q)
        start = time.perf_counter()
        boundary.rows(controller.state)
        boundary_us.append((time.perf_counter() - start) * 1e6)

    print(
        json.dumps(
            {
                "cycle_p50_us": round(float(np.median(cycle)), 1),
                "cycle_p99_us": round(float(np.percentile(cycle, 99)), 1),
                "solve_p50_us": round(float(np.median(solve)), 1),
                "quadprog_cycle_p50_us": round(float(np.median(timings["quadprog"])), 1),
                "rows": rows,
                "boundary_p50_us": round(float(np.median(boundary_us)), 1),
                "boundary_p99_us": round(float(np.percentile(boundary_us, 99)), 1),
                "boundary_triangles": len(cavity.triangles),
            }
        )
    )


if __name__ == "__main__":
    main()
