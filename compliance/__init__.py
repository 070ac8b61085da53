"""Compliance virtual fixtures (seed slides 103-106): what the operator feels on the master.

A leaf package: numpy, pinocchio (log3) and core (rotations, meshes) only.
"""

from compliance.base import Fixture
from compliance.compliance_fixture import ComplianceFixture
from compliance.config import check, load
from compliance.errors import ActiveGainError, ConfigError, FixtureError
from compliance.fixture_set import FixtureSet
from compliance.gains import SignedGains
from compliance.library import line_guidance, orientation_guidance, plane_forbidden_region, point_attractor
from compliance.mesh import MeshSurface, lumpy_sphere
from compliance.region_fixture import Region, RegionFixture
from compliance.surface_fixture import SurfaceFixture
from compliance.surfaces import Plane, Sphere

__all__ = [
    "ActiveGainError",
    "ComplianceFixture",
    "ConfigError",
    "Fixture",
    "FixtureError",
    "FixtureSet",
    "MeshSurface",
    "Plane",
    "Region",
    "RegionFixture",
    "SignedGains",
    "Sphere",
    "SurfaceFixture",
    "check",
    "line_guidance",
    "load",
    "lumpy_sphere",
    "orientation_guidance",
    "plane_forbidden_region",
    "point_attractor",
]
