"""Tissue surrogates: the membrane's characterization curve (slide 95), peeling, tearing;
Hunt-Crossley contact; phantoms."""

from __future__ import annotations

import numpy as np
import pytest

from core.mesh import MeshQuery
from sims.contact import HuntCrossleyParams, SlabContact, SphereContact
from sims.errors import SimError
from sims.membrane import FrontPath, MembraneParams, PeelableMembrane
from sims.phantoms import icosphere, load_into, lumps, sinus_cavity, skull_phantom

DT = 1e-3
PARAMS = MembraneParams(adhesion_hard=0.006, adhesion_soft=0.006, tensile_strength=0.0095)


def characterize(params: MembraneParams) -> tuple[list[float], list[float], list[float], PeelableMembrane]:
    """Slide 95: constant force 1-10 mN in 1 mN steps, 10 s holds; the tip displacement and the
    peeled length at the end of each hold. The force is held by placing the tip where the flap's
    tension equals it: at L (1 + eps(T)) from the front, L = L0 + u its natural length."""
    front = np.zeros(3)
    pull = np.array([0.0, 0.0, 1.0])  # a 90-degree peel: lift the flap, the front runs along +x
    membrane = PeelableMembrane(
        params, FrontPath(front, direction=[1.0, 0.0, 0.0]), grasp=front + 0.002 * pull
    )
    forces, displacements, peeled = [], [], []
    start = membrane.front + membrane.free_length * pull
    for millinewtons in range(1, 11):
        target = millinewtons * 1e-3
        for _ in range(10_000):
            tip = membrane.front + membrane.natural_length * (1.0 + membrane.law.strain_for(target)) * pull
            membrane.force_on_tool(tip, np.zeros(3), DT)
        forces.append(target)
        displacements.append(float(np.linalg.norm(tip - start)))
        peeled.append(membrane.peeled_length)
    return forces, displacements, peeled, membrane


def test_characterization_shows_toe_linear_and_failure_regions() -> None:
    forces, displacement, peeled, membrane = characterize(PARAMS)
    np.testing.assert_allclose(forces, np.arange(1, 11) * 1e-3)
    # Lifted at 90 degrees, G w = T (1 + eps) - W(eps): over the 6 mN adhesion from 5 mN on.
    law = membrane.law
    release = [t * (1.0 + law.strain_for(t)) - law.energy(law.strain_for(t)) for t in forces]
    peels = np.diff(np.r_[0.0, peeled]) > 0.0
    np.testing.assert_array_equal(peels[:9], np.array(release[:9]) > PARAMS.adhesion_hard)
    assert list(peels[:9]) == [False] * 4 + [True] * 5  # the law's numbers, not tuned ones
    steps = np.diff(np.r_[0.0, displacement])
    toe = steps[:2]  # 1, 2 mN: up to the 2 mN toe tension
    linear = steps[2:4]  # 3, 4 mN: stiff, equal steps
    failure = steps[4:9]  # 5-9 mN: the front peels during the hold
    assert toe[0] > toe[1] > linear[0]  # stiffening: fibre recruitment
    np.testing.assert_allclose(linear, linear[0], rtol=1e-6)
    assert np.all(failure > 10 * linear[0])  # creep: peeling, the displacement runs away
    assert np.all(np.diff(failure) > 0)  # faster peeling at higher force
    assert membrane.tear_events == 1  # at 10 mN, over the 9.5 mN tensile strength, once
    assert membrane.torn


def test_tension_law_is_continuous_and_its_inverse_holds() -> None:
    p = PARAMS
    below, above = p.tension(p.toe_stretch - 1e-12), p.tension(p.toe_stretch + 1e-12)
    assert above - below < 1e-9
    for tension in np.linspace(1e-5, 0.02, 50):
        assert p.tension(p.stretch_for(tension)) == pytest.approx(tension, rel=1e-9)
    assert p.tension(-0.001) == 0.0  # a slack flap pulls nothing


def test_anisotropic_adhesion_is_lower_along_the_soft_direction() -> None:
    params = MembraneParams(adhesion_hard=0.006, adhesion_soft=0.002, soft_direction=(1.0, 0.0, 0.0))
    membrane = PeelableMembrane(params, FrontPath(np.zeros(3), direction=[1, 0, 0]), grasp=[-0.001, 0, 0])
    assert membrane.adhesion(np.array([1.0, 0.0, 0.0])) == pytest.approx(0.002)
    assert membrane.adhesion(np.array([0.0, 1.0, 0.3])) == pytest.approx(0.006)
    assert membrane.adhesion(np.array([1.0, 1.0, 0.0])) == pytest.approx(0.004)


def test_capsulorhexis_front_follows_a_circle() -> None:
    path = FrontPath(np.array([0.003, 0.0, 0.001]), center=np.array([0.0, 0.0, 0.001]))
    quarter = path.at(0.003 * np.pi / 2)
    np.testing.assert_allclose(quarter, [0.0, 0.003, 0.001], atol=1e-15)
    with pytest.raises(SimError):
        FrontPath(np.zeros(3))


def test_membrane_params_are_validated() -> None:
    with pytest.raises(SimError, match="tensile_strength"):
        MembraneParams(adhesion_hard=0.01, tensile_strength=0.005)
    with pytest.raises(SimError, match="toe_tension"):
        MembraneParams(toe_tension=0.0)


def test_hunt_crossley_has_no_force_jump_and_only_pushes() -> None:
    params = HuntCrossleyParams(stiffness=300.0, exponent=1.5, damping=2.0)
    slab = SlabContact(np.zeros(3), [0, 0, 1], params)
    approaching = np.array([0.0, 0.0, -0.01])
    assert not np.any(slab.force_on_tool(np.array([0, 0, 1e-4]), approaching, DT))
    touching = slab.force_on_tool(np.array([0, 0, -1e-9]), approaching, DT)
    assert 0 < touching[2] < 1e-9  # continuous at touch-down, damping included
    deep = slab.force_on_tool(np.array([0, 0, -0.001]), approaching, DT)
    assert deep[2] == pytest.approx(300.0 * 0.001**1.5 * (1 + 2.0 * 0.01))
    withdrawing_fast = slab.force_on_tool(np.array([0, 0, -0.001]), np.array([0, 0, 1.0]), DT)
    assert not np.any(withdrawing_fast)  # 1 + alpha d_dot < 0: no pull


def test_sphere_contact_pushes_radially() -> None:
    sphere = SphereContact(np.zeros(3), 0.012, HuntCrossleyParams())
    direction = np.array([1.0, 2.0, 2.0]) / 3.0
    force = sphere.force_on_tool(direction * 0.0115, np.zeros(3), DT)
    np.testing.assert_allclose(force, HuntCrossleyParams().force(0.0005, 0.0) * direction, rtol=1e-12)


def test_sinus_cavity_is_large_closed_inward_and_seeded() -> None:
    cavity = sinus_cavity(seed=3)
    assert len(cavity.triangles) >= 182_000
    edges = np.sort(cavity.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    assert set(np.unique(edges, axis=0, return_counts=True)[1].tolist()) == {2}
    a, b, c = (cavity.vertices[cavity.triangles[:, i]] for i in range(3))
    signed_volume = np.sum(np.einsum("ij,ij->i", a, np.cross(b, c))) / 6.0
    assert signed_volume < 0  # triangles face into the cavity
    np.testing.assert_array_equal(sinus_cavity(seed=3).vertices, cavity.vertices)
    assert not np.array_equal(sinus_cavity(seed=4).vertices, cavity.vertices)


def test_skull_wire_is_embedded_under_the_surface() -> None:
    skull = skull_phantom(seed=1, wire_depth=0.001)
    assert skull.wire.shape[1] == 3 and len(skull.fiducials) >= 4
    # Every wire point lies 1 mm inside the surface along its radius, so its distance to the
    # surface is 1 mm times the cosine between radius and normal (over 0.9 on this skull).
    surface = MeshQuery(skull.mesh)
    for point in skull.wire[::10]:
        nearest, _ = surface.closest_triangle(point)
        outward = nearest - point
        assert 0.0009 < np.linalg.norm(outward) < 0.00101
        assert outward @ point > 0  # the surface lies outward of the wire: it is embedded


def test_icosphere_counts() -> None:
    for level in range(4):
        vertices, faces = icosphere(level)
        assert len(faces) == 20 * 4**level
        np.testing.assert_allclose(np.linalg.norm(vertices, axis=1), 1.0)


def reference_icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """The subdivision as first written, edges deduplicated as rows by np.unique(axis=0)."""
    vertices, faces = icosphere(0)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate((faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]])), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        midpoints = vertices[unique].mean(axis=1)
        midpoints /= np.linalg.norm(midpoints, axis=1, keepdims=True)
        ab, bc, ca = (len(vertices) + inverse.reshape(3, -1).T).T
        vertices = np.vstack((vertices, midpoints))
        a, b, c = faces.T
        quads = ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))
        faces = np.concatenate([np.stack(corners, 1) for corners in quads])
    return vertices, faces


def test_icosphere_and_lumps_equal_their_plain_forms_bit_for_bit() -> None:
    # The memory-lean forms (one int64 key per edge, lumps computed in place) must give the very
    # same bits: the skull's mesh is in the bit-identical reference traces.
    for level in range(5):
        for built, reference in zip(icosphere(level), reference_icosphere(level), strict=True):
            np.testing.assert_array_equal(built, reference)
    directions = icosphere(3)[0]
    bumps = lumps(directions, np.random.default_rng(7), count=12, amplitude=0.03, width=0.5)
    rng = np.random.default_rng(7)
    centers = rng.normal(size=(12, 3))
    centers /= np.linalg.norm(centers, axis=1, keepdims=True)
    heights = rng.uniform(-0.03, 0.03, size=12)
    np.testing.assert_array_equal(bumps, np.exp((directions @ centers.T - 1.0) / 0.5**2) @ heights)
    assert np.ptp(bumps) > 0.01  # the bumps are there, not a constant


def test_phantoms_load_into_pybullet_as_the_same_geometry() -> None:
    from sims.world import World

    cavity = sinus_cavity(seed=2, subdivisions=5)
    with World() as world:
        body = load_into(world, cavity, position=(0.1, 0.0, 0.0))
        # Rays from inside the cavity hit the walls where the arrays put them.
        directions = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0], [-0.6, 0.8, 0]])
        origin = np.array([0.1, 0.0, 0.0])
        hits = world.client.rayTestBatch([origin.tolist()] * 4, (origin + 0.1 * directions).tolist())
        for direction, hit in zip(directions, hits, strict=True):
            assert hit[0] == body
            distance = np.linalg.norm(np.array(hit[3]) - origin)
            # The wall along this ray, from the arrays: the closest radius among nearby vertices.
            radii = np.linalg.norm(cavity.vertices, axis=1)
            along = cavity.vertices @ direction / radii
            assert abs(distance - radii[np.argmax(along)]) < 0.001


def test_tissues_report_their_state_as_named_records() -> None:
    slab = SlabContact(np.zeros(3), np.array([0.0, 0.0, 1.0]), HuntCrossleyParams())
    slab.force_at((0.0, 0.0, -0.001), (0.0, 0.0, 0.0), 1e-3)
    state = slab.state()
    assert slab.channel == "tissue/contact" and len(slab.labels) == len(state) == 2
    assert state.depth == 0.001  # 1 mm below the surface through the origin
    assert state.force == slab.params.force(0.001, 0.0) > 0.0
