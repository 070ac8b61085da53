"""A phantom registered through its fiducials: what the controller knows of the anatomy.

A real system knows the anatomy through a registration with error. Each of the phantom's
fiducials is "touched" with a localization error of `fiducial_error` SD per axis (seeded); the
point-based rigid registration (core/registration.py: Arun/Horn, closed form) maps the model
onto the touches; the registered model, the true geometry moved by that transform, is what the
controller's constraints use. The physics keeps the true phantom. Figures: the FRE and the TRE at
the wire (its RMS and largest over the wire's vertices), or without a wire (the sinus) over the
mesh's vertices, in m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.checks import bounded, check_bounds
from core.registration import RigidTransform, fiducial_registration_error, register_points
from sims.errors import SimError

GEOMETRY_KEYS = ("vertices", "wire", "fiducials")  # the point sets a registration moves


@dataclass(frozen=True)
class RegistrationParams:
    """fiducial_error: the SD (m, per axis) of each fiducial's touch; seed: the touches' noise."""

    fiducial_error: float = bounded(0.0003, low=0.0, high=0.01, unit="m")
    seed: int = bounded(0, low=0, integer=True, unit="")

    def __post_init__(self) -> None:
        check_bounds(self, "sim.registration", error=SimError)


@dataclass(frozen=True)
class RegisteredPhantom:
    """The registration's transform (model -> believed world), its FRE (m), its TRE at the wire
    (RMS and largest, m; over the mesh's vertices without a wire) and the geometry the
    controller uses."""

    transform: RigidTransform
    fre: float
    tre_rms: float | None
    tre_max: float | None
    geometry: dict[str, np.ndarray]

    def summary(self) -> dict[str, float | None]:
        return {
            "registration_fre_m": self.fre,
            "registration_tre_rms_m": self.tre_rms,
            "registration_tre_max_m": self.tre_max,
        }


def register_phantom(geometry: dict[str, np.ndarray], params: RegistrationParams) -> RegisteredPhantom:
    """Touch the phantom's fiducials with noise, register, and move its geometry by the result."""
    if "fiducials" not in geometry:
        raise SimError("sim.registration: expected a phantom with fiducials (the skull), got one without")
    fiducials = geometry["fiducials"]
    rng = np.random.default_rng(params.seed)
    touched = fiducials + rng.normal(0.0, params.fiducial_error, fiducials.shape)
    transform = register_points(fiducials, touched)
    registered = dict(geometry)
    for key in GEOMETRY_KEYS:
        if key in geometry:
            registered[key] = transform.apply(geometry[key])
    tre_rms = tre_max = None
    # at the wire (the skull's task); without one, over the mesh's vertices (the sinus's walls:
    # a rigid motion's error is convex in the point, so its largest over the vertices bounds it
    # over the whole surface)
    targets = "wire" if "wire" in geometry else "vertices" if "vertices" in geometry else None
    if targets is not None:
        errors = np.linalg.norm(registered[targets] - geometry[targets], axis=1)
        tre_rms, tre_max = float(np.sqrt(np.mean(errors**2))), float(errors.max())
    fre = fiducial_registration_error(transform, fiducials, touched)
    return RegisteredPhantom(transform, fre, tre_rms, tre_max, registered)
