"""The `needle_pad` tissue entry (docs/study_suturing.md): a Hunt-Crossley slab with marked entry
and exit points, and the needle held at the tool tip that pierces it (core/needle.py).

    tissue:
      kind: needle_pad
      point: [x, y, z]          # m, on the surface
      normal: [0, 0, 1]         # outward
      entry: [x, y, z]          # m, on the surface: where the needle should go in
      exit: [x, y, z]           # m, on the surface: where it should come out
      needle: {radius: 0.008, arc_deg: 135.0, axis: [0, -1, 0]}   # m, degrees (a 3/8 circle), tip frame
      stiffness: ..., exponent: ..., damping: ...   # the pad's Hunt-Crossley law
      fiducials: [[x, y, z], ...]   # m, optional: marks a `sim.registration` touches (>= 3, not collinear)

With `sim.registration` (docs/registration.md), the fiducials are touched with noise and
registered (sims/registration.py); the fixtures aim at the marked points and the normal moved by
that transform (`registered`), the physics and the metrics keep the true ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from core import schema as js
from core.config import Reader
from core.needle import Needle
from core.registration import RigidTransform
from sims.contact import HuntCrossleyParams
from sims.needle_pad import NeedlePad
from sims.registration import RegisteredPhantom, RegistrationParams, register_phantom

ON_SURFACE_M = 1e-6  # m: the marked points may lie this far off the surface (rounding of a file)
# m: the shortest entry-exit distance: ten times the fixtures' default band (0.1 mm), so that
# the marked points are told apart by the fixtures that hold the needle to them
MIN_CHORD_M = 1e-3
_CONTACT = ("stiffness", "exponent", "damping")


@dataclass(frozen=True)
class NeedlePadSpec:
    """The pad's surface (point, outward unit normal; m, world), its marked points and law, and
    the needle of the tool that sutures it."""

    point: np.ndarray
    normal: np.ndarray
    entry: np.ndarray
    exit: np.ndarray
    needle: Needle
    params: HuntCrossleyParams
    name: str | None = None
    fiducials: np.ndarray | None = None  # (N, 3) m: the marks a registration touches

    records = ("needle_pad",)

    def registered(self, params: RegistrationParams) -> RegisteredPhantom:
        """The pad as a registration knows it: its fiducials touched with noise and registered
        (sims/registration.py); its TRE (RMS and largest, m) at the marked points."""
        if self.fiducials is None:
            raise ValueError("needle_pad: a registration needs the pad's fiducials")
        known = register_phantom({"fiducials": self.fiducials}, params)
        moved = self.moved(known.transform)
        errors = np.linalg.norm([moved.entry - self.entry, moved.exit - self.exit], axis=1)
        geometry = {**known.geometry, "marks": np.stack([moved.entry, moved.exit])}
        tre_rms, tre_max = float(np.sqrt(np.mean(errors**2))), float(errors.max())
        return RegisteredPhantom(known.transform, known.fre, tre_rms, tre_max, geometry)

    def moved(self, transform: RigidTransform) -> NeedlePadSpec:
        """The pad moved by a rigid transform: its surface point, marked points and fiducials
        transformed, its normal rotated (what the fixtures aim at when the pad is registered)."""
        point, entry, exit_point = transform.apply(np.stack([self.point, self.entry, self.exit]))
        fiducials = None if self.fiducials is None else transform.apply(self.fiducials)
        normal = transform.rotation @ self.normal
        return replace(self, point=point, normal=normal, entry=entry, exit=exit_point, fiducials=fiducials)

    def build(self, robot) -> NeedlePad:
        return NeedlePad(self.point, self.normal, self.params, self.needle, self.entry, self.exit, robot)

    def layers(self) -> tuple[HuntCrossleyParams, ...]:
        return (self.params,)


def _needle(reader: Reader, value: object, key: str) -> Needle:
    table = reader.mapping(value, key, (), ("radius", "arc_deg", "axis", "mount_deg"), none_is_empty=True)
    radius = reader.number(table.get("radius", 0.008), f"{key}.radius", positive=True, maximum=0.05, unit="m")
    arc = reader.number(
        table.get("arc_deg", 135.0), f"{key}.arc_deg", positive=True, maximum=359.0, unit="deg"
    )
    axis = reader.direction(table.get("axis", [0.0, -1.0, 0.0]), f"{key}.axis")
    if abs(axis[2]) > 1e-9:
        raise reader.fail(f"{key}.axis", table["axis"], "a direction across the tool axis (tip frame z = 0)")
    mount = reader.number(
        table.get("mount_deg", 0.0), f"{key}.mount_deg", minimum=-180.0, maximum=180.0, unit="deg"
    )
    return Needle(
        radius, math.radians(arc), tuple((axis / np.linalg.norm(axis)).tolist()), math.radians(mount)
    )


def read_needle_pad(reader: Reader, table: dict, key: str) -> NeedlePadSpec:
    """The entry; the marked points must lie on the surface, at least MIN_CHORD_M apart and
    within the needle's reach (their distance below its diameter), and the needle's arc must
    span the bite (above 2 asin(d / 2 r))."""
    normal = reader.direction(table["normal"], f"{key}.normal")
    point = reader.vector(table["point"], f"{key}.point", unit="m")
    needle = _needle(reader, table.get("needle"), f"{key}.needle")
    marked = {}
    for name in ("entry", "exit"):
        marked[name] = reader.vector(table[name], f"{key}.{name}", unit="m")
        off = float(normal @ (marked[name] - point))
        if abs(off) > ON_SURFACE_M:
            raise reader.fail(
                f"{key}.{name}", table[name], f"a point on the pad's surface (it is {off:.3g} m off)"
            )
    chord = float(np.linalg.norm(marked["exit"] - marked["entry"]))
    if not MIN_CHORD_M <= chord < 2.0 * needle.radius:
        what = f"a point {MIN_CHORD_M:g} m <= d < 2 r = {2 * needle.radius:g} m from the entry"
        what += f" (the needle's reach); d = {chord:.4g} m"
        raise reader.fail(f"{key}.exit", table["exit"], what)
    # The point goes in at the entry and out at the exit only if the needle spans the chord's
    # arc of its circle, 2 asin(d / 2 r) (slide 66: the bite's circle of the needle's radius).
    bite = 2.0 * math.asin(chord / (2.0 * needle.radius))
    if not needle.arc > bite:
        what = f"an arc above {math.degrees(bite):.4g} deg, the bite's 2 asin(d / 2 r) for d = {chord:.4g} m"
        what += f" and r = {needle.radius:g} m"
        raise reader.fail(f"{key}.needle.arc_deg", math.degrees(needle.arc), what)
    params = reader.params(HuntCrossleyParams, {k: table[k] for k in _CONTACT if k in table}, key)
    fiducials = None
    if table.get("fiducials") is not None:
        fiducials = reader.points(table["fiducials"], f"{key}.fiducials")
        centred = fiducials - fiducials.mean(axis=0)
        if len(fiducials) < 3 or np.linalg.matrix_rank(centred, tol=1e-9) < 2:
            raise reader.fail(f"{key}.fiducials", table["fiducials"], "3 or more points, not collinear")
    return NeedlePadSpec(point, normal, marked["entry"], marked["exit"], needle, params, fiducials=fiducials)


FIELDS: dict[str, js.Schema] = {
    "point": js.vector(unit="m", note="A point on the surface."),
    "normal": js.direction("Outward."),
    "entry": js.vector(unit="m", note="On the surface: where the needle should enter."),
    "exit": js.vector(unit="m", note="On the surface: where it should leave (1 mm to 2 r from the entry)."),
    "needle": js.mapping(
        {
            "radius": js.number(positive=True, maximum=0.05, unit="m", note="Default 0.008."),
            "arc_deg": js.number(positive=True, maximum=359.0, unit="deg", note="Default 135 (3/8 circle)."),
            "axis": js.direction("The needle plane's normal in the tip frame (z = 0). Default [0, -1, 0]."),
            "mount_deg": js.number(
                minimum=-180.0,
                maximum=180.0,
                unit="deg",
                note="The needle turned about its axis at the butt. Default 0.",
            ),
        },
        null=True,
    ),
    "fiducials": js.nullable(js.points(min_items=3, note="Marks a sim.registration touches (m).")),
    **js.params(HuntCrossleyParams)["properties"],
}
