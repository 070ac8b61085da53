"""Region-matrix fixture (slide 106): diagonal orthant gains reproduce slide 104."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from conftest import rotations, vector3
from hypothesis import given, settings
from hypothesis import strategies as st
from test_compliance_fixture import BO, KO, P_C, R_C, R_O, TAU, B, G, K, full_fixture

from compliance import ActiveGainError, FixtureError, Region, RegionFixture


def orthant_regions() -> list[Region]:
    """The per-axis fixture as 64 regions, one per sign pattern of [q; theta]."""
    negative = {
        "k": np.concatenate((K.negative, KO.negative)),
        "b": np.concatenate((B.negative, BO.negative)),
        "g": np.concatenate((G.negative, TAU.negative)),
    }
    positive = {
        "k": np.concatenate((K.positive, KO.positive)),
        "b": np.concatenate((B.positive, BO.positive)),
        "g": np.concatenate((G.positive, TAU.positive)),
    }
    regions = []
    for signs in itertools.product((-1.0, 1.0), repeat=6):
        pick = np.array(signs) > 0
        regions.append(
            Region(
                stiffness=np.diag(np.where(pick, positive["k"], negative["k"])),
                damping=np.diag(np.where(pick, positive["b"], negative["b"])),
                bias=np.where(pick, positive["g"], negative["g"]),
                signs=signs,
            )
        )
    return regions


REGION = RegionFixture(
    "orthants", orthant_regions(), position_rotation=R_C, position_origin=P_C, orientation_rotation=R_O
)


@settings(max_examples=150)
@given(position=vector3, velocity=vector3, rotation=rotations(), omega=vector3)
def test_diagonal_orthant_regions_equal_the_per_axis_fixture(position, velocity, rotation, omega) -> None:
    position = position * 0.01
    expected = full_fixture().evaluate(position, rotation, velocity, omega)
    np.testing.assert_allclose(REGION.evaluate(position, rotation, velocity, omega), expected, atol=1e-12)


@settings(max_examples=30)
@given(
    seed=st.integers(0, 2**32 - 1), count=st.integers(1, 40), timeout=st.one_of(st.none(), st.integers(0, 50))
)
def test_region_vectorised_equals_looped(seed, count, timeout) -> None:
    rng = np.random.default_rng(seed)
    P, V, W = rng.normal(size=(count, 3)) * 0.01, rng.normal(size=(count, 3)), rng.normal(size=(count, 3))
    R = np.array([pin.exp3(rng.normal(size=3)) for _ in range(count)])
    args = dict(position_rotation=R_C, position_origin=P_C, orientation_rotation=R_O, timeout_cycles=timeout)
    looped_fixture = RegionFixture("a", orthant_regions(), **args)
    batched_fixture = RegionFixture("b", orthant_regions(), **args)
    looped = np.array([looped_fixture.evaluate(P[i], R[i], V[i], W[i]) for i in range(count)])
    np.testing.assert_allclose(batched_fixture.evaluate_many(P, R, V, W), looped, atol=1e-10)


def test_halfspace_regions_first_match_wins_and_coupling() -> None:
    # Region 0: the slab 0 < z <= 2 mm, with a z-to-torque coupling; region 1: everything else
    # below 2 mm. Above 2 mm nothing matches and the fixture is silent.
    coupled = np.zeros((6, 6))
    coupled[2, 2] = -100.0
    coupled[3, 2] = -0.5  # N m per m of z: translation drives a torque, what slide 106 allows
    slab = Region(
        stiffness=coupled,
        signs=[0, 0, 1, 0, 0, 0],
        halfspace_normals=[[0, 0, 1, 0, 0, 0]],
        halfspace_offsets=[0.002],
    )
    below = Region(
        stiffness=np.diag([0, 0, -1000.0, 0, 0, 0]),
        halfspace_normals=[[0, 0, 1, 0, 0, 0]],
        halfspace_offsets=[0.002],
    )
    fixture = RegionFixture("slab", [slab, below], allow_active=True)
    at = lambda z: fixture.evaluate(np.array([0.0, 0.0, z]), np.eye(3), np.zeros(3), np.zeros(3))  # noqa: E731
    np.testing.assert_allclose(at(0.001), [0, 0, -0.1, -0.0005, 0, 0], atol=1e-15)
    np.testing.assert_allclose(at(-0.001), [0, 0, 1.0, 0, 0, 0], atol=1e-15)
    assert not np.any(at(0.003))
    assert fixture.region_index(np.array([0, 0, 0.003, 0, 0, 0])) == -1


def test_region_passivity_check_uses_the_symmetric_part() -> None:
    active = np.zeros((6, 6))
    active[0, 0] = 10.0
    with pytest.raises(ActiveGainError, match=r"regions\[0\].stiffness"):
        RegionFixture("active", [Region(stiffness=active)])
    skew = np.zeros((6, 6))
    skew[0, 1], skew[1, 0] = -5.0, 5.0  # x^T K x = 0: stores nothing, but is not conservative
    assert RegionFixture("skew", [Region(stiffness=skew - np.eye(6))]) is not None
    with pytest.raises(FixtureError):
        Region(stiffness=np.zeros((5, 6)))
    with pytest.raises(FixtureError):
        Region(stiffness=np.zeros((6, 6)), signs=[2, 0, 0, 0, 0, 0])
