"""Individual operators (`operator.subject: N`): the hand parameters of subject N, drawn from
documented distributions (docs/operator.md, "Subjects"), the same for the same N on any machine.

Each drawn parameter is lognormal around its default, `x = default exp(s z)`, z standard normal,
with the log-SD s chosen so that the central 95 % of subjects span the literature's range:
tremor RMS and drift SD a factor of 4 (s = ln 2 / 1.96: 50-200 um around 100 um), the visual
delay and the speed a factor of 2 (s = ln 2 / (2 x 1.96): 0.106-0.212 s around 0.15 s, 0.71-1.41
x the scripted speed). Explicit `operator.hand` keys override the draws.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sims.hand import HandParams

_STREAM = 0x5355  # subjects' own random stream: a subject does not depend on the session's seed
FACTOR_4 = math.log(2.0) / 1.96  # log-SD: 95 % within a factor of 4 (x / 2 to x 2)
FACTOR_2 = math.log(2.0) / (2.0 * 1.96)  # 95 % within a factor of 2 (x / sqrt 2 to x sqrt 2)
# field: log-SD, in the order they are drawn (a new field goes at the end: old subjects stay)
SPREAD: dict[str, float] = {
    "tremor_amplitude": FACTOR_4,
    "drift_sigma": FACTOR_4,
    "visual_delay": FACTOR_2,
    "speed_factor": FACTOR_2,
}
MAX_SUBJECT = 2**31 - 1


def subject_hand(subject: int, base: HandParams | None = None) -> dict[str, Any]:
    """Subject `subject`'s drawn hand parameters (a dict of HandParams fields), lognormal around
    `base`'s values (default: HandParams())."""
    base = base or HandParams()
    z = np.random.default_rng([_STREAM, subject]).standard_normal(len(SPREAD))
    return {
        name: getattr(base, name) * math.exp(s * float(draw))
        for (name, s), draw in zip(SPREAD.items(), z, strict=True)
    }
