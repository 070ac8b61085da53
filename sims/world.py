"""The PyBullet world: DIRECT by default, 1 ms steps, contact settings for sub-millimetre work.

Determinism: the world is built after `resetSimulation` with deterministic overlapping pairs,
so the same construction and the same calls give bit-identical states (docs/references.md,
"PyBullet").
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from types import ModuleType

from core.checks import bounded
from sims.errors import SimError

pybullet: ModuleType  # imported by the first World: reading configs needs no physics (nor its banner)

GRAVITY = (0.0, 0.0, -9.81)


@dataclass(frozen=True)
class WorldParams:
    """timestep (s, 1 ms by default: PyBullet's own default is 1/240 s); solver_iterations;
    contact_slop (m): the penetration PyBullet tolerates before pushing bodies apart (default
    1e-5 leaves 10 um, 1e-6 leaves 1 um: docs/references.md, "PyBullet"); friction: lateral
    coefficient given to phantoms (coefficients multiply between bodies, so the tool's is 1)."""

    timestep: float = bounded(0.001, low=0.0, strict=True, high=0.01, unit="s")
    solver_iterations: int = bounded(100, low=1, integer=True)
    contact_slop: float = bounded(1e-6, low=0.0, unit="m")
    friction: float = 0.3
    gui: bool = False

    def __post_init__(self) -> None:
        if not (isinstance(self.timestep, float | int) and 0 < self.timestep <= 0.01):
            raise SimError(f"timestep: expected seconds in (0, 0.01], got {self.timestep!r}")
        if not (isinstance(self.solver_iterations, int) and self.solver_iterations >= 1):
            raise SimError(f"solver_iterations: expected an integer >= 1, got {self.solver_iterations!r}")
        if not (isinstance(self.contact_slop, float | int) and self.contact_slop >= 0):
            raise SimError(f"contact_slop: expected metres >= 0, got {self.contact_slop!r}")


@contextlib.contextmanager
def _silenced_stdout() -> Iterator[None]:
    """PyBullet's C code prints 'argv[0]=' on stdout when it connects, and its build banner on
    stderr when it is imported; keep both clean for tools that read them (JSON summaries,
    benchmarks, a refused run's one error line). Only around the import and the connection:
    a Python error there is raised, not printed, so nothing of ours is lost."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no file descriptors 1 and 2 (embedded interpreters): nothing to protect
        yield
        return
    try:
        with open(os.devnull, "w") as sink:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


class World:
    """A PyBullet client configured for the slave side. Use as a context manager or `close()`."""

    def __init__(self, params: WorldParams | None = None) -> None:
        global pybullet
        params = params or WorldParams()
        self.params = params
        with _silenced_stdout():  # the import prints PyBullet's build banner, the connection argv[0]
            import pybullet
            from pybullet_utils.bullet_client import BulletClient

            self.client = BulletClient(connection_mode=pybullet.GUI if params.gui else pybullet.DIRECT)
        self.client.resetSimulation()
        self.client.setPhysicsEngineParameter(
            fixedTimeStep=params.timestep,
            numSolverIterations=params.solver_iterations,
            numSubSteps=0,
            contactSlop=params.contact_slop,
            deterministicOverlappingPairs=1,
        )
        self.client.setGravity(*GRAVITY)
        self.client_id: int = self.client._client  # for direct pybullet calls in hot paths
        self.timestep = params.timestep
        self.steps = 0

    def step(self) -> None:
        pybullet.stepSimulation(physicsClientId=self.client_id)
        self.steps += 1

    @property
    def time(self) -> float:
        return self.steps * self.timestep

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None  # type: ignore[assignment]

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
