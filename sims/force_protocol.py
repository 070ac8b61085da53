"""The force-controlled protocol of the tissue characterization (seed slide 95): a constant tip
force along a direction, stepped from `start` to `stop` by `step`, each level held `dwell` s
(the seed's experiment: 1 to 10 mN by 1 mN every 10 s; docs/study_tissue_characterization.md).

Written as an operator script segment (sims/script.py):

  {force_steps: [dx, dy, dz], start: N, step: N, stop: N, dwell: s, travel: m}

It places one `force` segment per level (`levels`). In cooperative mode the hand holds the
handle force gamma F d for the level's tip force F along the unit d: uForce's admittance
x_dot = alpha (F_h - gamma F_t) (slide 91) is then an integral controller on the tip force,
at rest where F_t = F_h / gamma = F d (sims/operator.py; the session's gamma). The protocol
ends early, its remaining levels skipped, once the tip as the operator sees it has moved more
than `travel` m (at most MAX_TRAVEL_M) from where the protocol began, or the tissue tore (the
flap peeled off or tore: nothing holds the tool back; sims/plan.py). The levels rise (step >=
MIN_STEP_N); a script holds one protocol, not as its last step, and no relative step after it
(sims/script.py).
"""

from __future__ import annotations

import math

from core import schema as js
from core.config import Reader

MAX_LEVELS = 1000  # a protocol's levels: more is a typo (1 mN steps over a 1 N range)
FORCE_N = 1.0  # the largest level (N): a tip force sensor of the seed's tools reads tens of mN
DEFAULT_DWELL_S = 10.0  # the seed's 10 s a level (slide 95)
# m: 5 mm, 2.5 lengths of the study's 2 mm flap (docs/study_tissue_characterization.md)
DEFAULT_TRAVEL_M = 0.005
# m: the longest travel, 3 cm (docs/study_tissue_characterization.md): a few flap lengths, and
# while a level runs nothing but the travel stops the tool (it moves at alpha gamma F once the
# tissue gives way: 5 mm/s at 10 mN), so a larger one is a typo that runs the tool far away
MAX_TRAVEL_M = 0.03
# N: the smallest step, 1 uN (a thousandth of the seed's 1 mN step): a smaller one is a typo,
# and (stop - start) / step overflows
MIN_STEP_N = 1e-6
_ON_GRID = 1e-6  # of a step: how near a whole number of steps stop must lie


def levels(start: float, step: float, stop: float) -> tuple[float, ...] | None:
    """The tip forces (N) start, start + step, ..., stop; None when stop - start is not a whole
    number of steps (within 1e-6 of a step) of the step's sign, or there are over MAX_LEVELS."""
    count = (stop - start) / step
    if not math.isfinite(count) or abs(count) > MAX_LEVELS:
        return None
    whole = round(count)
    if whole < 0 or abs(count - whole) > _ON_GRID or whole + 1 > MAX_LEVELS:
        return None
    return tuple(round(start + i * step, 15) for i in range(whole)) + (stop,)


def read_force_steps(reader: Reader, entry: dict, key: str) -> tuple:
    """(direction (3,), levels (N), dwell (s), travel (m)) of a `force_steps` entry."""
    direction = reader.direction(entry["force_steps"], f"{key}.force_steps")
    direction = direction / float(math.sqrt(direction @ direction))
    bounds = {"positive": True, "maximum": FORCE_N, "unit": "N"}
    for name in ("start", "step", "stop"):
        if name not in entry:
            raise reader.fail(f"{key}.{name}", None, f"the protocol's {name} force (N)")
    start = reader.number(entry["start"], f"{key}.start", **bounds)
    stop = reader.number(entry["stop"], f"{key}.stop", **bounds)
    # Rising levels only: the curve's rule reads the dwells as a loading (teleop/study/tissue_curve.py)
    step = reader.number(entry["step"], f"{key}.step", maximum=FORCE_N, unit="N")
    if step < MIN_STEP_N:
        raise reader.fail(
            f"{key}.step",
            step,
            f"a step of at least {MIN_STEP_N:g} N: the levels rise (a descending protocol is not"
            " read: the curve's rule reads the dwells as a loading)",
        )
    found = levels(start, step, stop)
    if found is None:
        raise reader.fail(
            f"{key}.stop",
            stop,
            f"start {start:g} N plus a whole number (0 to {MAX_LEVELS - 1}) of steps of {step:g} N",
        )
    dwell = reader.number(
        entry.get("dwell", DEFAULT_DWELL_S), f"{key}.dwell", positive=True, maximum=86400.0, unit="s"
    )
    travel = reader.number(
        entry.get("travel", DEFAULT_TRAVEL_M), f"{key}.travel", positive=True, maximum=MAX_TRAVEL_M, unit="m"
    )
    return direction, found, dwell, travel


FIELDS: dict[str, js.Schema] = {
    "force_steps": js.direction("The tip force's direction: the tool pulls (pushes) the tissue along it."),
    "start": js.number(positive=True, maximum=FORCE_N, unit="N", note="The first level's tip force."),
    "step": js.number(minimum=MIN_STEP_N, maximum=FORCE_N, unit="N", note="Between levels (rising)."),
    "stop": js.number(
        positive=True, maximum=FORCE_N, unit="N", note="The last level: start + a whole number of steps."
    ),
    "dwell": {
        **js.number(positive=True, maximum=86400.0, unit="s", note="Each level's hold."),
        "default": DEFAULT_DWELL_S,
    },
    "travel": {
        **js.number(
            positive=True,
            maximum=MAX_TRAVEL_M,
            unit="m",
            note="The protocol ends once the seen tip moved this far (or the tissue tore).",
        ),
        "default": DEFAULT_TRAVEL_M,
    },
}
