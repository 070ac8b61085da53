"""Compliance fixture timings; prints one JSON line. Run with `make bench`."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import compliance
from compliance import (
    ComplianceFixture,
    FixtureSet,
    MeshSurface,
    SignedGains,
    line_guidance,
    lumpy_sphere,
    orientation_guidance,
    plane_forbidden_region,
    point_attractor,
)

ROOT = Path(__file__).resolve().parents[1]


def per_call_us(function, repeats: int = 20_000, rounds: int = 5) -> float:
    """Median over `rounds` of the mean time per call, in microseconds."""
    samples = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            function()
        samples.append((time.perf_counter() - start) / repeats * 1e6)
    return float(np.median(samples))


def main() -> None:
    rng = np.random.default_rng(0)
    position, velocity = np.array([0.001, -0.002, -0.0015]), np.array([0.01, 0.0, -0.02])
    rotation, omega = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.1, 0.2, -0.1])

    floor = compliance.load(ROOT / "configs/fixtures/floor.yaml")["floor"]
    floor.refresh(None)
    single = per_call_us(lambda: floor.evaluate(position, rotation, velocity, omega))

    gains = SignedGains([-100.0, -200.0, -300.0], [-400.0, -500.0, -600.0])
    full = ComplianceFixture(
        "full",
        position_rotation=pin.rpy.rpyToMatrix(0.3, -0.4, 1.1),
        orientation_rotation=pin.rpy.rpyToMatrix(-0.2, 0.5, 0.7),
        stiffness=gains,
        damping=SignedGains.symmetric([-2.0] * 3),
        bias=SignedGains([0.1] * 3, [-0.1] * 3),
        orientation_stiffness=SignedGains.symmetric([-0.1] * 3),
        orientation_damping=SignedGains.symmetric([-0.01] * 3),
        torque_bias=SignedGains([0.01] * 3, [-0.01] * 3),
    )
    single_full = per_call_us(lambda: full.evaluate(position, rotation, velocity, omega))

    fixtures = FixtureSet(
        [
            point_attractor("home", [0.0, 0.0, 0.01], stiffness=100.0, damping=1.0),
            line_guidance("line", [0, 0, 0], [0, 0, 1], stiffness=200.0, damping=0.5),
            plane_forbidden_region("wall", [0, 0, -0.002], [0, 0, 1], stiffness=1000.0, damping=2.0),
            orientation_guidance("axis", [0, 0, 1], stiffness=0.5, damping=0.01),
        ]
    )
    set4 = per_call_us(lambda: fixtures.evaluate(position, rotation, velocity, omega))

    count = 200_000
    P, V, W = rng.normal(size=(count, 3)) * 0.01, rng.normal(size=(count, 3)), rng.normal(size=(count, 3))
    R = np.array([pin.exp3(w) for w in rng.normal(size=(count, 3))])
    full.evaluate_many(P[:1000], R[:1000], V[:1000], W[:1000], count_timeout=False)
    timings = []
    for _ in range(5):
        start = time.perf_counter()
        full.evaluate_many(P, R, V, W, count_timeout=False)
        timings.append(time.perf_counter() - start)
    vectorized = count / float(np.median(timings))

    # A 182,400-triangle closed mesh (the seed's sinus model has 182,000). Tracking queries follow
    # a tool path 0.5-1.5 mm off the surface in 25 um steps (25 mm/s at 1 kHz), as a surface
    # fixture sees them; cold queries are independent random points within 2 mm of the surface.
    mesh = lumpy_sphere(0.02, 301, 304, amplitude=0.05, lobes=6)
    surface = MeshSurface(mesh)
    phase = np.linspace(0.0, 1.0, 5000)
    path = np.stack(
        (np.cos(2 * np.pi * phase), np.sin(2 * np.pi * phase), 0.3 * np.sin(6 * np.pi * phase)), axis=1
    )
    path *= ((0.0205 + 0.001 * np.sin(20 * np.pi * phase)) / np.linalg.norm(path, axis=1))[:, None]
    directions = rng.normal(size=(5000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    cold = directions * (0.02 + rng.uniform(-0.002, 0.002, size=(5000, 1)))

    def query_us(points: np.ndarray, tracking: bool) -> list[float]:
        samples = []
        for point in points:
            if not tracking:
                surface.query.forget()
            start = time.perf_counter()
            surface.query.closest_triangle(point)
            samples.append((time.perf_counter() - start) * 1e6)
        return samples

    tracking_us = query_us(path, tracking=True)
    cold_us = query_us(cold, tracking=False)

    print(
        json.dumps(
            {
                "single_us": round(single, 2),
                "single_full_us": round(single_full, 2),
                "set4_us": round(set4, 2),
                "vectorized_poses_per_s": round(vectorized),
                "mesh_query_us": round(float(np.median(tracking_us)), 2),
                "mesh_query_p99_us": round(float(np.percentile(tracking_us, 99)), 2),
                "mesh_query_cold_us": round(float(np.median(cold_us)), 2),
                "mesh_triangles": len(mesh.triangles),
            }
        )
    )


if __name__ == "__main__":
    main()
