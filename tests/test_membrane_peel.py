"""The membrane's peel as an extensible strip (Kendall 1975, sims/membrane.py): energy, arrest, the
threshold against the angle, the strain law's length scaling, a pull along the substrate; and the
adhesion field along the path. No tuned numbers: every expectation is the mechanics' own."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from sims.adhesion_field import AdhesionField, AdhesionFieldParams, AdhesionPatch
from sims.errors import SimError
from sims.membrane import FrontPath, MembraneParams, PeelableMembrane

DT = 1e-3
LIFT = np.array([0.0, 0.0, 0.002])  # the grasp, 2 mm above the front at the origin
STIFF = MembraneParams(  # a stiff flap (1e5 N/m): strains of 1e-4 at most at the threshold
    toe_tension=1e-4,
    toe_stretch=1e-9,
    toe_curvature=1e8,
    adhesion_hard=0.004,
    adhesion_soft=0.004,
    tensile_strength=0.05,
)


def _flap(params: MembraneParams, path: FrontPath | None = None, grasp=LIFT) -> PeelableMembrane:
    return PeelableMembrane(params, path or FrontPath(np.zeros(3), direction=[1.0, 0.0, 0.0]), grasp)


def _pulled(membrane: PeelableMembrane, theta: float, tension: float) -> np.ndarray:
    """Where the tip holds `tension` at peel angle theta (the front advances along +x)."""
    e = np.array([-math.cos(theta), 0.0, math.sin(theta)])
    length = membrane.natural_length * (1.0 + membrane.law.strain_for(tension))
    return membrane.front + length * e


def measured_threshold(params: MembraneParams, theta: float, steps: int = 20_000) -> float:
    """The tension (N) at which the front first moves, the tip loading the flap slowly at a
    fixed angle (a ramp to 1.1 x the inextensible threshold over `steps` steps)."""
    membrane = _flap(params)
    ceiling = 1.1 * params.adhesion_hard / (1.0 - math.cos(theta))
    for k in range(1, steps + 1):
        tension = ceiling * k / steps
        membrane.force_on_tool(_pulled(membrane, theta, tension), np.zeros(3), DT)
        if membrane.peeled_length > 0.0:
            return tension
    raise AssertionError(f"no peel at {math.degrees(theta)} degrees up to {ceiling} N")


def extensible_threshold(params: MembraneParams, theta: float) -> float:
    """T with T (1 + eps - cos theta) - W(eps) = G_c w, eps = eps(T), at the initial length."""
    law = params.strain_law(float(np.linalg.norm(LIFT)))

    def excess(t: float) -> float:
        eps = law.strain_for(t)
        return t * (1.0 + eps - math.cos(theta)) - law.energy(eps) - params.adhesion_hard

    return brentq(excess, 1e-9, params.tensile_strength, xtol=1e-15)


ANGLES = (30, 45, 60, 90, 135, 180)


def test_the_threshold_falls_with_the_angle_as_the_closed_form() -> None:
    # T*(theta) = G_c w / (1 - cos theta) in the inextensible limit; a stiff flap's measured
    # threshold is the extensible one within the ramp's resolution (1.1 T* / 20000 a step).
    measured = [measured_threshold(STIFF, math.radians(a)) for a in ANGLES]
    closed = [STIFF.adhesion_hard / (1.0 - math.cos(math.radians(a))) for a in ANGLES]
    exact = [extensible_threshold(STIFF, math.radians(a)) for a in ANGLES]
    assert all(a > b for a, b in itertools.pairwise(measured))  # falls with the angle
    np.testing.assert_allclose(measured, exact, rtol=1.2e-4)  # a step of the ramp
    np.testing.assert_allclose(exact, closed, rtol=2e-3)  # strains of 1e-4: nearly inextensible


def test_a_pull_along_the_substrate_tears_before_it_peels() -> None:
    # At 0 degrees G w = T eps - W(eps) (the complementary energy alone): for this flap
    # (L0 = 2 mm) it reaches G_c w only at 11.2 mN, past the 9.5 mN tensile strength, so the flap
    # tears with the front where it was.
    membrane = _flap(MembraneParams(adhesion_hard=0.004, adhesion_soft=0.004, tensile_strength=0.0095))
    assert extensible_threshold_or_none(membrane.params, 0.0) is None
    for k in range(1, 20_001):
        membrane.force_on_tool(_pulled(membrane, 0.0, 0.01 * k / 20_000), np.zeros(3), DT)
        if membrane.torn:
            break
    assert membrane.torn and membrane.tear_events == 1
    assert membrane.peeled_length == 0.0 and membrane.surface_energy == 0.0


def extensible_threshold_or_none(params: MembraneParams, theta: float) -> float | None:
    try:
        return extensible_threshold(params, theta)
    except ValueError:  # no root below the tensile strength
        return None


def test_at_a_fixed_tip_the_front_arrests_where_g_meets_g_c() -> None:
    membrane = _flap(MembraneParams(adhesion_hard=0.004, adhesion_soft=0.004, tensile_strength=0.0095))
    tip = _pulled(membrane, math.radians(90), 0.006)  # 1.5 x the threshold, then held still
    speeds = []
    for _ in range(3):
        before = membrane.peeled_length
        for _ in range(2000):
            membrane.force_on_tool(tip, np.zeros(3), DT)
        speeds.append((membrane.peeled_length - before) / 2.0)
    assert speeds[0] > 0.0 and speeds[2] < 1e-6 * speeds[0]  # it stops
    assert membrane.energy_release == pytest.approx(membrane.adhesion(tip - membrane.front), rel=1e-6)


def test_the_same_strain_gives_the_same_tension_at_l_and_at_2l() -> None:
    params = MembraneParams(adhesion_hard=0.004, adhesion_soft=0.004, tensile_strength=0.0095)
    short, long = _flap(params), _flap(params)
    long.peeled_length = long.free_length  # L = 2 L0, the front 2 mm along its path
    long.front = long.path.at(long.peeled_length)
    for strain in (1e-4, 0.1, 0.25, 0.4):  # toe, its end, linear
        for membrane in (short, long):  # lifted straight up: dt = 0, the front stays
            tip = membrane.front + np.array([0.0, 0.0, membrane.natural_length * (1 + strain)])
            membrane.force_on_tool(tip, (0, 0, 0), 0.0)
        assert short.tension == pytest.approx(long.tension, rel=1e-12)
        assert long.strain == pytest.approx(strain, rel=1e-12)
    # the same stretch is half the strain at 2 L: the flap is softer as it lengthens
    slope = [
        (m.law.tension(0.3 + 1e-7) - m.law.tension(0.3)) / (1e-7 * m.natural_length) for m in (short, long)
    ]
    assert slope[1] == pytest.approx(slope[0] / 2.0, rel=1e-6)
    assert short.law.tension(params.toe_stretch / short.free_length) == pytest.approx(
        params.tension(params.toe_stretch)
    )


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), circle=st.booleans())
def test_work_on_the_flap_is_its_energy_plus_new_surface_plus_dissipation(seed: int, circle: bool) -> None:
    # A random pull (the tip's velocity a random walk, lifting): the work done on the flap is the
    # energy it stores, the surface created and the front's viscous dissipation, to the time
    # step's accuracy; so the surface created never exceeds the work.
    rng = np.random.default_rng(seed)
    path = FrontPath(np.zeros(3), center=[0.003, 0.001, 0.0]) if circle else None
    params = MembraneParams(adhesion_hard=0.004, adhesion_soft=0.002, tensile_strength=0.05)
    membrane = _flap(params, path)
    tip, velocity, work = LIFT.copy(), np.array([0.0, 0.0, 5e-4]), 0.0
    force = np.array(membrane.force_on_tool(tip, (0, 0, 0), DT))
    for _ in range(3000):
        velocity += rng.normal(0.0, 5e-5, 3)
        velocity[2] = abs(velocity[2])
        step = tip + velocity * DT
        new = np.array(membrane.force_on_tool(step, (0, 0, 0), DT))
        work += -0.5 * (force + new) @ (step - tip)  # the tip's work on the flap (trapezoid)
        force, tip = new, step
    stored = membrane.elastic_energy + membrane.surface_energy + membrane.dissipated_energy
    assert membrane.surface_energy <= work
    assert stored == pytest.approx(work, rel=2e-3)


def test_a_stiff_flap_steps_to_its_arrest_not_past_it() -> None:
    # The front's step is implicit: for a stiff flap one explicit step of (G w - G_c w) dt / eta
    # went 100 x past G = G_c (the flap then slack), and a slow lift created 9.5 x the work done
    # as surface. Held at 1.5 x the threshold, backward Euler's first step leaves G w above G_c w
    # by eta du / dt (never below it), and the next steps close the rest; lifted slowly, the work
    # balances and the surface stays within it.
    membrane = _flap(STIFF)
    tip = _pulled(membrane, math.radians(90), 1.5 * STIFF.adhesion_hard)
    critical = membrane.adhesion(tip - membrane.front)
    first = membrane.peeled_length
    membrane.force_on_tool(tip, (0, 0, 0), DT)
    excess = membrane.energy_release - critical
    rate = (membrane.peeled_length - first) * STIFF.peel_viscosity / DT
    assert membrane.tension > 0.0 and excess == pytest.approx(rate, rel=1e-6)
    assert 0.0 < excess < 0.02 * (1.5 * STIFF.adhesion_hard - critical)
    for _ in range(30):
        membrane.force_on_tool(tip, (0, 0, 0), DT)
    assert abs(membrane.energy_release - critical) < 1e-6 * excess
    lifted = _flap(STIFF)
    tip, work = LIFT.copy(), 0.0
    force = np.array(lifted.force_on_tool(tip, (0, 0, 0), DT))
    for _ in range(4000):  # straight up at 0.2 mm/s
        step = tip + np.array([0.0, 0.0, 2e-4 * DT])
        new = np.array(lifted.force_on_tool(step, (0, 0, 0), DT))
        work += -0.5 * (force + new) @ (step - tip)
        force, tip = new, step
    assert lifted.peeled_length > 5e-4 and lifted.surface_energy <= work
    stored = lifted.elastic_energy + lifted.surface_energy + lifted.dissipated_energy
    assert stored == pytest.approx(work, rel=2e-3)


def test_a_circular_front_advances_along_its_tangent() -> None:
    path = FrontPath(np.array([0.003, 0.0, 0.001]), center=np.array([0.0, 0.0, 0.001]))
    for u in (0.0, 0.002, 0.007):
        difference = (np.array(path.at_floats(u + 1e-7)) - np.array(path.at_floats(u - 1e-7))) / 2e-7
        np.testing.assert_allclose(path.tangent_floats(u), difference, atol=1e-7)


def test_the_strain_energy_is_the_integral_of_the_tension() -> None:
    law = MembraneParams().strain_law(0.002)
    for strain in (1e-5, 0.1, law.toe_strain, 0.4):
        h = 1e-7
        derivative = (law.energy(strain + h) - law.energy(strain - h)) / (2 * h)
        assert derivative == pytest.approx(law.tension(strain), rel=1e-5)
    assert law.energy(-0.1) == 0.0 and law.energy(0.0) == 0.0
    for length in (0.0, 5e-5, math.nan):
        with pytest.raises(SimError, match="grasp"):
            MembraneParams().strain_law(length)
    for curvature, stretch in ((2e6, 0.0005), (1e-300, 1e-300)):  # exp overflows, or the toe vanishes
        with pytest.raises(SimError, match="toe_curvature"):
            MembraneParams(toe_curvature=curvature, toe_stretch=stretch)


@settings(max_examples=300, deadline=None)
@given(
    strain=st.one_of(st.floats(-1.0, 3.0), st.sampled_from([0.0, 0.25, 1e-300])),
    length=st.floats(1e-4, 0.01),
)
def test_tension_and_energy_in_one_call_are_the_two_methods_floats(strain: float, length: float) -> None:
    law = MembraneParams().strain_law(length)
    for eps in (strain, law.toe_strain, math.nextafter(law.toe_strain, 0.0)):  # the toe's end too
        assert law.tension_and_energy(eps) == (law.tension(eps), law.energy(eps))


# --- the adhesion field ---------------------------------------------------------------------


def test_the_field_has_its_mean_cv_and_correlation_length() -> None:
    length = 0.001
    params = AdhesionFieldParams(cv=0.3, correlation_length=length, seed=4, extent=2.0)
    field = AdhesionField(params)
    values = np.array(field.values)  # 16,000 correlation lengths of it
    assert values.mean() == pytest.approx(1.0, abs=0.02)
    assert values.std() / values.mean() == pytest.approx(0.3, rel=0.05)
    z = np.log(values)
    z = (z - z.mean()) / z.std()
    lag = round(length / field.step)
    assert float(np.mean(z[:-lag] * z[lag:])) == pytest.approx(math.exp(-1.0), abs=0.03)
    again = AdhesionField(params)
    assert again.values == field.values  # seeded
    assert (
        AdhesionField(AdhesionFieldParams(cv=0.3, seed=5)).values
        != AdhesionField(AdhesionFieldParams(cv=0.3, seed=4)).values
    )


def test_a_wide_field_keeps_its_cv_and_is_read_between_its_points() -> None:
    # 10,000 correlation lengths: about 6,000 independent values, so the sample's mean and SD
    # of log f scatter by about 2 % and 1 % (seeds 0-5: within 4 % and 2 %).
    field = AdhesionField(AdhesionFieldParams(cv=1.5, correlation_length=0.001, seed=9, extent=10.0))
    values = np.array(field.values)
    assert values.mean() == pytest.approx(1.0, abs=0.06)  # a lognormal of CV 1.5: a heavy tail
    assert np.log(values).std() == pytest.approx(math.sqrt(math.log1p(1.5**2)), rel=0.03)
    for i in (0, 17, 4000):
        assert field.factor(i * field.step) == pytest.approx(values[i], rel=1e-12)
        middle = 0.5 * (values[i] + values[i + 1])
        assert field.factor((i + 0.5) * field.step) == pytest.approx(middle, rel=1e-12)
    assert field.factor(-1.0) == values[0] and field.factor(99.0) == values[-1]


def test_a_patch_multiplies_the_adhesion_over_its_span() -> None:
    patch = AdhesionPatch(position=0.003, length=0.001, factor=2.5)
    field = AdhesionField(AdhesionFieldParams(patches=(patch,)))
    assert [field.factor(u) for u in (0.0, 0.0029999, 0.003, 0.0039999, 0.004)] == [1, 1, 2.5, 2.5, 1]
    membrane = PeelableMembrane(
        MembraneParams(adhesion_hard=0.004, adhesion_soft=0.004, tensile_strength=0.0095),
        FrontPath(np.zeros(3), direction=[1.0, 0.0, 0.0]),
        LIFT,
        field,
    )
    membrane.peeled_length = 0.0035
    assert membrane.adhesion(np.array([0.0, 0.0, 1.0])) == pytest.approx(0.01)
    with pytest.raises(SimError, match="factor"):
        AdhesionPatch(factor=0.0)
    assert AdhesionField(AdhesionFieldParams()).factor(0.01) == 1.0  # uniform: no field


def _reference_step(membrane: PeelableMembrane, tip: tuple[float, float, float]) -> tuple[float, ...]:
    """The flap's step as first written: every balance, and the pull, computed afresh from the
    path and the field at the peeled length (no place kept between steps). Returns the force on
    the tool; it advances `membrane` (its `_advance` is the solver under test elsewhere)."""
    if membrane.torn:
        membrane.tension = 0.0
        return (0.0, 0.0, 0.0)
    u = membrane.peeled_length
    release, critical = membrane._balance_at(tip, u)
    if release > critical:
        advance, release, critical = membrane._advance(tip, release, critical, DT)
        membrane.surface_energy += critical * advance
        membrane.dissipated_energy += (release - critical) * advance
        membrane.peeled_length += advance
    membrane.energy_release = release
    front = membrane.path.at_floats(membrane.peeled_length)
    membrane._balance_at(tip, membrane.peeled_length)  # the geometry at the front's new place
    membrane._place(membrane.peeled_length)
    assert membrane._front == front
    return membrane._pull()


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31), circle=st.booleans())
def test_the_kept_place_gives_the_same_floats_as_each_step_afresh(seed: int, circle: bool) -> None:
    rng = np.random.default_rng(seed)
    field = AdhesionField(AdhesionFieldParams(cv=0.3, seed=seed % 1000, extent=0.01))
    path = FrontPath(np.zeros(3), center=[-0.003, 0.0, 0.0]) if circle else None
    params = MembraneParams(adhesion_hard=0.004, adhesion_soft=0.003, soft_direction=(0.6, 0.8, 0.0))
    kept = PeelableMembrane(params, path or FrontPath(np.zeros(3), direction=[1.0, 0.0, 0.0]), LIFT, field)
    afresh = PeelableMembrane(params, kept.path, LIFT, field)
    tip = LIFT.copy()
    for _ in range(400):
        tip = tip + rng.normal(0.0, 2e-6, 3) + np.array([0.0, 0.0, 4e-6])  # a lift, wandering
        point = tuple(tip.tolist())
        assert kept.force_at(point, (0.0, 0.0, 0.0), DT) == _reference_step(afresh, point)
        assert (kept.peeled_length, kept.tension, kept.energy_release) == (
            afresh.peeled_length,
            afresh.tension,
            afresh.energy_release,
        )
    assert kept.peeled_length > 0.0 or kept.torn  # the pull peeled (or tore): both paths ran
