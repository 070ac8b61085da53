"""The controller (its compiled cycle, and the general build-and-solve path) on the standard
problem (7-DOF arm; 6 boundary planes, a 3 mm sphere as a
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
    CompiledCycle,
    ConstrainedController,
    JointMotion,
    RemoteCenterOfMotion,
    SlaveCollision,
    StayWithinSphere,
    TipTracking,
)
from teleop.controller.anatomy import MeshBoundary


def standard_problem(controller: ConstrainedController) -> list:
    controller.state.update(ARM_HOME)
    tip, axis = controller.state.tip_position.copy(), controller.state.tool_axis.copy()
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
    controller = ConstrainedController(model, model.getFrameId("tool_tip"))
    constraints = standard_problem(controller)
    objectives = [TipTracking(1.0, 0.1), JointMotion(0.01)]
    rows = len(controller.build(ARM_HOME, [], constraints).h)
    compiled = CompiledCycle(controller, objectives, constraints)
    cycle, solve, general = [], [], []
    for run in ("compiled", "general"):
        q = ARM_HOME.copy()
        for tick in range(3000):
            desired = np.r_[0.01e-3 * np.array([np.cos(tick / 300), np.sin(tick / 300), -0.5]), 0, 0, 0]
            start = time.perf_counter()
            if run == "compiled":
                solution = compiled.step(q, {"tip": desired})
                cycle.append((time.perf_counter() - start) * 1e6)
                solve.append(solution.solve_us)
            else:
                solution = controller.step(q, objectives, {"tip": desired}, constraints)
                general.append((time.perf_counter() - start) * 1e6)
            q = q + solution.dq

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
                "general_cycle_p50_us": round(float(np.median(general)), 1),
                "rows": rows,
                "boundary_p50_us": round(float(np.median(boundary_us)), 1),
                "boundary_p99_us": round(float(np.percentile(boundary_us, 99)), 1),
                "boundary_triangles": len(cavity.triangles),
            }
        )
    )


if __name__ == "__main__":
    main()
