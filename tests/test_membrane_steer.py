"""The steering peel front (sims/membrane_steer.py, docs/tissue.md "The steering front"): the
heading's closed forms, its curvature bound, the energy balance, and its config reader."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sims.config import parse_sim
from sims.errors import SimConfigError
from sims.membrane import MembraneParams
from sims.membrane_steer import (
    MAX_TURN_FROM_START,
    SteeringMembrane,
    SteerPath,
    driving_force,
    driving_slopes,
    steer_heading,
)

DT = 1e-3
ISOTROPIC = MembraneParams(adhesion_hard=0.004, adhesion_soft=0.004, tensile_strength=0.05)


def _vectors(a: float, beta: float, b: float, sigma: float) -> tuple[tuple, tuple, float]:
    """(p, s, k) for D = a cos(psi - beta) - b sin^2(psi - sigma): p = a (cos, sin) beta, s unit."""
    return (a * math.cos(beta), a * math.sin(beta)), (math.cos(sigma), math.sin(sigma)), b


def _settle(psi: float, a: float, beta: float, b: float, sigma: float, turn: float = 1e-3) -> float:
    pull, soft, excess = _vectors(a, beta, b, sigma)
    for _ in range(20_000):
        psi = steer_heading(psi, pull, soft, excess, turn)
    return psi


@settings(max_examples=40, deadline=None)
@given(beta=st.floats(-math.pi, math.pi), off=st.floats(-2.8, 2.8), a=st.floats(1e-4, 1e-2))
def test_isotropic_heading_turns_to_the_in_plane_pull(beta: float, off: float, a: float) -> None:
    # b = 0: D = a cos(psi - beta), its one maximum the pull's in-plane direction.
    assert math.remainder(_settle(beta + off, a, beta, 0.0, 0.3) - beta, math.tau) == pytest.approx(
        0.0, abs=1e-9
    )


@settings(max_examples=40, deadline=None)
@given(sigma=st.floats(-math.pi, math.pi), ratio=st.floats(0.05, 0.95), b=st.floats(1e-4, 1e-2))
def test_a_pull_across_the_soft_axis_settles_at_the_closed_form(sigma: float, ratio: float, b: float) -> None:
    # beta = sigma + 90 deg, a = 2 b ratio < 2 b: D' = cos x (a - 2 b sin x), so psi -> sigma + asin(a / 2b).
    a = 2.0 * b * ratio
    psi = _settle(sigma + 0.5 * math.asin(ratio), a, sigma + math.pi / 2, b, sigma)
    assert math.remainder(psi - sigma, math.tau) == pytest.approx(math.asin(ratio), abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(
    psi=st.floats(-4.0, 4.0),
    a=st.floats(0.0, 1e-2),
    beta=st.floats(-4.0, 4.0),
    b=st.floats(-1e-2, 1e-2),
    sigma=st.floats(-4.0, 4.0),
    turn=st.floats(0.0, 0.5),
)
def test_a_step_turns_at_most_its_bound_and_never_down_the_slope(psi, a, beta, b, sigma, turn) -> None:
    pull, soft, excess = _vectors(a, beta, b, sigma)
    new = steer_heading(psi, pull, soft, excess, turn)
    assert abs(new - psi) <= turn * (1 + 1e-12) + 2 * math.ulp(psi)  # psi + turn rounds
    h = 1e-5  # the slope by a central difference of D, not the formula the code uses
    slope = (driving_force(psi + h, pull, soft, excess) - driving_force(psi - h, pull, soft, excess)) / (
        2 * h
    )
    assert (new - psi) * slope >= -1e-9 * abs(new - psi) * (a + abs(b))  # it climbs D (or stays)


@settings(max_examples=100, deadline=None)
@given(
    psi=st.floats(-4.0, 4.0),
    a=st.floats(0.0, 1e-2),
    beta=st.floats(-4.0, 4.0),
    b=st.floats(-1e-2, 1e-2),
    sigma=st.floats(-4.0, 4.0),
)
def test_the_slopes_are_the_central_differences_of_d(psi, a, beta, b, sigma) -> None:
    # D is in N (|D| <= 2e-2): h = 1e-4 leaves a truncation of h^2 |D'''| / 6 < 1e-10 N.
    pull, soft, excess = _vectors(a, beta, b, sigma)
    slope, curvature = driving_slopes(psi, pull, soft, excess)
    h = 1e-4
    up, here, down = (driving_force(psi + x, pull, soft, excess) for x in (h, 0.0, -h))
    assert slope == pytest.approx((up - down) / (2 * h), abs=1e-9)
    assert curvature == pytest.approx((up - 2 * here + down) / (h * h), abs=1e-6)


def test_a_pull_exactly_from_behind_keeps_the_heading_exactly() -> None:
    # beta = atan2(0, -x) = pi: sin(0 - pi) rounds to -1.2e-16; the cross product d x p is 0.
    for excess in (0.0, 0.003):  # isotropic, and a soft axis along d
        assert steer_heading(0.0, (-0.004, 0.0), (1.0, 0.0), excess, 0.1) == 0.0
    assert math.sin(0.0 - math.atan2(0.0, -1.0)) != 0.0  # what the angle form would have read


def _membrane(
    params: MembraneParams, heading=(1.0, 0.0, 0.0), grasp=(0.0005, 0.0, 0.001)
) -> SteeringMembrane:
    return SteeringMembrane(params, SteerPath(np.zeros(3), np.array(heading)), np.array(grasp))


def test_an_isotropic_flap_pulled_straight_along_its_heading_goes_straight() -> None:
    # Folded over the attached part in the plane of d: e_p along d, the heading's slope 0.
    membrane = _membrane(ISOTROPIC)
    tip, velocity = np.array([0.0005, 0.0, 0.001]), np.array([4e-4, 0.0, 0.0])
    for _ in range(8000):
        tip = tip + velocity * DT
        membrane.force_on_tool(tip, np.zeros(3), DT)
    assert membrane.peeled_length > 5e-4
    assert membrane.path.heading == 0.0
    assert membrane.front[1] == 0.0 and membrane.front[0] == pytest.approx(membrane.peeled_length, rel=1e-12)


def test_the_front_turns_within_its_curvature_and_not_while_still() -> None:
    # A pull at 90 degrees to the heading: the front turns toward it, by at most 2 du / w a step;
    # then held still, it arrests and its heading stays.
    membrane = _membrane(ISOTROPIC)
    tip, velocity = np.array([0.0, 0.0005, 0.001]), np.array([0.0, 4e-4, 0.0])
    heading, length = membrane.path.heading, 0.0
    for k in range(9000):
        if k < 6000:
            tip = tip + velocity * DT
        membrane.force_on_tool(tip, np.zeros(3), DT)
        turned, advanced = membrane.path.heading - heading, membrane.peeled_length - length
        assert abs(turned) <= 2.0 * advanced / ISOTROPIC.width * (1 + 1e-9) + 1e-15
        heading, length = membrane.path.heading, membrane.peeled_length
    assert 0.3 < heading < math.pi / 2  # turned toward +y, not past the pull
    still = membrane.path.heading
    for _ in range(500):
        membrane.force_on_tool(tip, np.zeros(3), DT)
    assert membrane.path.heading == still


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), angle=st.floats(0.0, math.pi))
def test_work_on_a_steering_flap_is_its_energy_plus_surface_plus_dissipation(seed: int, angle: float) -> None:
    # The line front's invariant (tests/test_membrane_peel.py) for a front that turns, anisotropic.
    rng = np.random.default_rng(seed)
    soft = (math.cos(angle), math.sin(angle), 0.0)
    params = MembraneParams(
        adhesion_hard=0.004, adhesion_soft=0.001, soft_direction=soft, tensile_strength=0.05
    )
    membrane = _membrane(params)
    tip, velocity, work = np.array([0.0005, 0.0, 0.001]), np.array([3e-4, 0.0, 3e-4]), 0.0
    force = np.array(membrane.force_on_tool(tip, (0, 0, 0), DT))
    for _ in range(3000):
        velocity += rng.normal(0.0, 5e-5, 3)
        velocity[2] = abs(velocity[2])
        step = tip + velocity * DT
        new = np.array(membrane.force_on_tool(step, (0, 0, 0), DT))
        work += -0.5 * (force + new) @ (step - tip)
        force, tip = new, step
    stored = membrane.elastic_energy + membrane.surface_energy + membrane.dissipated_energy
    assert membrane.peeled_length > 0.0
    assert membrane.surface_energy <= work
    assert stored == pytest.approx(work, rel=2e-3)


def test_adhesion_is_read_along_the_heading() -> None:
    # G_c w = A_soft + (A_hard - A_soft) sin^2 phi with phi between d and the soft axis, whatever the pull.
    params = MembraneParams(adhesion_hard=0.004, adhesion_soft=0.001, soft_direction=(0.0, 1.0, 0.0))
    membrane = _membrane(params, heading=(1.0, 1.0, 0.0))
    _, critical = membrane._balance(
        (0.0, 0.0, 0.001), 0.0, (0.0, 0.0, 0.0), membrane.path.tangent_floats(0.0), 1.0
    )
    assert critical == pytest.approx(0.001 + 0.003 * 0.5, rel=1e-12)


def _sim(path: dict, substrate: dict | None = None) -> dict:
    tissue = {"kind": "membrane", "front": [0.001, 0.0, 0.139], "path": path}
    if substrate is not None:
        tissue["substrate"] = substrate
    return {"robot": {"kind": "steady_hand"}, "tissue": tissue}


def test_the_reader_builds_a_steering_front_and_refuses_a_tilted_one() -> None:
    config = parse_sim(_sim({"steer": [2.0, 0.0, 0.0]}), "x.yaml")
    (spec,) = config.tissues
    assert isinstance(spec.path, SteerPath) and spec.path.direction.tolist() == [1.0, 0.0, 0.0]
    with pytest.raises(SimConfigError, match=r"x.yaml: sim.tissue.path.steer.*horizontal"):
        parse_sim(_sim({"steer": [1.0, 0.0, 0.1]}), "x.yaml")
    with pytest.raises(SimConfigError, match=r"sim.tissue.path.steer.*non-zero"):
        parse_sim(_sim({"steer": [0.0, 0.0, 0.0]}), "x.yaml")
    with pytest.raises(SimConfigError, match=r"sim.tissue.substrate.normal.*steering"):
        parse_sim(_sim({"steer": [1.0, 0.0, 0.0]}, {"normal": [0.0, 1.0, 1.0]}), "x.yaml")


def test_a_steering_membrane_records_its_front() -> None:
    membrane = _membrane(ISOTROPIC)
    assert len(membrane.state()) == len(membrane.labels) == 9
    assert membrane.state()[5:] == (0.0, 0.0, 0.0, 0.0)


def test_the_scene_draws_a_steering_front_where_it_was_recorded() -> None:
    from teleop.scene.moving import STEER_TRACK_STEP, Columns, Moving, front_params

    params = front_params(SteerPath(np.zeros(3), np.array([1.0, 0.0, 0.0])))
    assert params["steer"] is True
    flap = Moving("world/tissue/membrane/flap", "flap", ("tip/position", "tissue/peel"), 10, params)
    peeled = Moving("world/tissue/membrane/peeled", "peeled", ("tissue/peel",), 10, params)
    columns = Columns([flap, peeled], None)
    peel = np.zeros((4, 9))
    peel[:, 5] = [0.0, 1e-5, 2e-4, 3e-4]  # the front's x: the second is within a track step
    peel[:, 6] = [0.0, 0.0, 1e-4, 2e-4]
    assert columns._flap(flap, np.ones((4, 3)), peel) is not None
    columns._peeled(peeled, peel)
    track = np.array(columns.tracks[peeled.entity])
    assert track[:, 0].tolist() == [0.0, 2e-4, 3e-4]  # kept at least STEER_TRACK_STEP apart
    assert np.all(np.linalg.norm(np.diff(track, axis=0), axis=1) >= STEER_TRACK_STEP)


def test_an_even_pull_from_behind_never_turns_the_front_past_its_bound() -> None:
    # Even adhesion, heading +x, pulled back over the bare flap at 45 degrees, a little off the
    # axis so that the front turns: unbounded it turned 0 -> 105 -> 202 degrees (back over its
    # bare patch). Bounded, it stops at 90 degrees and the cut steps are counted.
    membrane = _membrane(ISOTROPIC, grasp=(-0.001, 0.0, 0.001))
    tip, velocity = np.array([-0.001, 1e-5, 0.001]), np.array([-2e-4, 0.0, 2e-4])
    largest = 0.0
    for _ in range(12_000):
        tip = tip + velocity * DT
        membrane.force_on_tool(tip, np.zeros(3), DT)
        largest = max(largest, abs(membrane.path.heading))
    assert membrane.peeled_length > 1e-3 and not membrane.torn
    assert largest == pytest.approx(MAX_TURN_FROM_START, abs=1e-12)  # it reached the bound, no further
    assert membrane.steer_limited > 0 and membrane.summary()["steer_limited"] == membrane.steer_limited
    x = membrane.front[0]
    assert x >= 0.0  # never back along the initial heading, over the bare patch


def test_the_record_peel_angle_and_the_adhesion_are_the_new_headings() -> None:
    params = MembraneParams(adhesion_hard=0.004, adhesion_soft=0.001, soft_direction=(0.0, 1.0, 0.0))
    membrane = _membrane(params, grasp=(0.0, 0.0005, 0.001))
    tip, velocity = np.array([0.0, 0.0005, 0.001]), np.array([0.0, 4e-4, 0.0])
    for _ in range(6000):
        tip = tip + velocity * DT
        membrane.force_on_tool(tip, np.zeros(3), DT)
        if membrane.path.heading != 0.0:
            break
    psi = membrane.path.heading
    assert psi != 0.0
    e = (tip - membrane.front) / np.linalg.norm(tip - membrane.front)
    d = np.array([math.cos(psi), math.sin(psi), 0.0])
    assert membrane.peel_angle == pytest.approx(math.acos(-e @ d), abs=1e-12)
    # G_c w along d: soft along y, so sin^2 phi = cos^2 psi, whatever the pull given
    expected = 0.001 + 0.003 * math.cos(psi) ** 2
    assert membrane.adhesion(np.array([1.0, 0.0, 0.0])) == pytest.approx(expected, rel=1e-12)
