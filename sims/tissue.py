"""What every tissue surrogate is to the slave side: a force on the tool tip, per physics step,
and a state record the session traces under the tissue's own channel.

A session may hold several (`sim.tissues`, docs/tissue.md "Layers"): their forces on the tip add,
and each records its own channel, `tissue/<record>` or, for an entry with a `name`,
`tissue/<name>/<record>` (`record_channel`).

Tissues are computed in Python (PyBullet soft bodies fail at mm/mN scale: docs/references.md,
"PyBullet") and applied with `applyExternalForce`. Each implements `force_at` in floats, the slave side's
per-step call; `force_on_tool` is the same for numpy arrays (tests, scripts).
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

Vec3 = tuple[float, float, float]


# Record names a tissue's channel ends with, `tissue/force` (the sum on every tissue) and the
# unnamed tissues' scene entities (`world/tissue/surface`, `world/tissue/membrane/...`): no
# entry's name may be one of them, or its channels would nest under another's.
RESERVED_NAMES = ("force", "state", "peel", "contact", "substrate", "surface", "membrane")


def record_channel(name: str | None, record: str) -> str:
    """The trace entity of a tissue's record: `tissue/<record>` unnamed (a session's one tissue,
    as before layers), `tissue/<name>/<record>` named."""
    return f"tissue/{record}" if name is None else f"tissue/{name}/{record}"


class Tissue:
    """A tissue surrogate. Subclasses set `record` (the last part of `channel`, the trace entity
    of `state()`) and `labels` (its fields, with units), and count their failures (a tear) in
    `faults`, described by `fault_text()`; `summary()` gives their figures for the session
    summary. `name` (None: unnamed) places the channel (`record_channel`) and prefixes the
    summary's figures (`named_summary`)."""

    record: ClassVar[str] = "state"
    labels: ClassVar[tuple[str, ...]] = ()
    faults: int = 0
    name: str | None = None

    @property
    def channel(self) -> str:
        return record_channel(self.name, self.record)

    def named_summary(self) -> dict[str, float]:
        """`summary()`, each figure prefixed `<name>_` when the tissue is named."""
        figures = self.summary()
        return figures if self.name is None else {f"{self.name}_{k}": v for k, v in figures.items()}

    def force_at(self, tip: Vec3, tip_velocity: Vec3, dt: float) -> Vec3:
        """World force (N) the tissue exerts on the tool tip at `tip` (m) moving at
        `tip_velocity` (m/s), advancing the tissue's state by `dt` (s)."""
        raise NotImplementedError

    def state(self) -> NamedTuple:
        """The tissue's state after the last step, a named record in the order of `labels`."""
        raise NotImplementedError

    def fault_text(self) -> str:
        """What the last failure was (called when `faults` has grown)."""
        return "tissue failed"

    def summary(self) -> dict[str, float]:
        return {}

    def force_on_tool(self, tip: np.ndarray, tip_velocity: np.ndarray, dt: float) -> np.ndarray:
        """`force_at` for arrays: the force (3,) in N."""
        return np.array(self.force_at(tuple(tip.tolist()), tuple(np.asarray(tip_velocity).tolist()), dt))
