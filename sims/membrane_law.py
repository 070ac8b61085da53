"""The membrane flap's tension law: toe - linear - failure (fibrous tissue, seed slide 95), given in
stretch at the flap's initial length and run in strain (sims/membrane.py has the equations)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from core.checks import bounded, check_bounds
from sims.errors import SimError

MIN_FLAP_LENGTH = 1e-4  # m: a grasp nearer the front makes the strain law's constants absurd
# b s_toe, the toe's exponent at its end: e^700 is near the largest float; below 1e-6 the toe's
# expm1 ratios lose their digits (the toe is then a straight line anyway).
MIN_TOE_SPAN, MAX_TOE_SPAN = 1e-6, 700.0


@dataclass(frozen=True)
class MembraneParams:
    """The tension law at the flap's initial length (toe tension, stretch and curvature; the
    strain law follows it, module docstring), G_c w per direction (`adhesion_*`), the tensile
    strength, the peel viscosity eta and the width w."""

    toe_tension: float = bounded(0.002, low=0.0, strict=True, unit="N")  # at the end of the toe
    toe_stretch: float = bounded(0.0005, low=0.0, strict=True, unit="m")
    toe_curvature: float = bounded(8000.0, low=0.0, strict=True, unit="1/m")
    adhesion_hard: float = bounded(0.004, low=0.0, strict=True, unit="N")
    # lower than hard for an anisotropic membrane
    adhesion_soft: float = bounded(0.004, low=0.0, strict=True, unit="N")
    soft_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    tensile_strength: float = bounded(0.009, low=0.0, strict=True, unit="N")
    # 1 mN over the adhesion peels 1 mm/s
    peel_viscosity: float = bounded(1.0, low=0.0, strict=True, unit="N s/m")
    width: float = bounded(0.002, low=0.0, strict=True, unit="m")  # for the peeled area

    def __post_init__(self) -> None:
        names = (
            "toe_tension",
            "toe_stretch",
            "toe_curvature",
            "adhesion_hard",
            "adhesion_soft",
            "tensile_strength",
            "peel_viscosity",
            "width",
        )
        check_bounds(self, "tissue", names, error=SimError)
        span = self.toe_curvature * self.toe_stretch
        if not MIN_TOE_SPAN <= span <= MAX_TOE_SPAN:  # e^(b s) overflows, or the toe is a line
            raise SimError(
                f"tissue.toe_curvature: expected toe_curvature x toe_stretch within"
                f" [{MIN_TOE_SPAN:g}, {MAX_TOE_SPAN:g}],"
                f" got {self.toe_curvature} x {self.toe_stretch} = {span:.3g}"
            )
        if self.tensile_strength <= max(self.adhesion_hard, self.adhesion_soft):
            raise SimError(
                "tissue.tensile_strength: expected above the adhesion strengths, or it could never peel"
            )

    @cached_property  # the tension law runs every physics step: its constants are kept
    def linear_modulus(self) -> float:
        """E (N/m), the slope of the linear region, equal to the toe's slope at s_toe."""
        b, s = self.toe_curvature, self.toe_stretch
        return self.toe_tension * b * math.exp(b * s) / (math.exp(b * s) - 1.0)

    def stiffness_at(self, tension: float) -> float:
        """dT/ds (N/m) at `tension`: the toe's slope, at most E, the linear region's."""
        if tension >= self.toe_tension:
            return self.linear_modulus
        b = self.toe_curvature
        return b * (tension + self.toe_tension / self._toe_span)

    def damping_at(self, tension: float) -> float:
        """The tension law has no rate term (N s/m)."""
        return 0.0

    def tension(self, stretch: float) -> float:
        if stretch <= 0.0:
            return 0.0
        b, s_toe, t_toe = self.toe_curvature, self.toe_stretch, self.toe_tension
        if stretch < s_toe:
            return t_toe * math.expm1(b * stretch) / self._toe_span
        return t_toe + self.linear_modulus * (stretch - s_toe)

    @cached_property
    def _toe_span(self) -> float:
        return math.expm1(self.toe_curvature * self.toe_stretch)

    def strain_law(self, initial_length: float) -> StrainLaw:
        """The law in strain for a flap of initial length L0 (m): this law in stretch at L0."""
        if not initial_length >= MIN_FLAP_LENGTH:
            raise SimError(
                f"tissue.grasp: expected a flap at least {MIN_FLAP_LENGTH} m from the front to the"
                f" grasp (the law in strain divides by it), got {initial_length:.3g} m"
            )
        return StrainLaw(
            self.toe_tension,
            self.toe_stretch / initial_length,
            self.toe_curvature * initial_length,
            self.linear_modulus * initial_length,
        )

    def stretch_for(self, tension: float) -> float:
        """Inverse of `tension` (for force-controlled protocols)."""
        if tension <= 0.0:
            return 0.0
        if tension < self.toe_tension:
            b = self.toe_curvature
            return math.log1p(tension / self.toe_tension * math.expm1(b * self.toe_stretch)) / b
        return self.toe_stretch + (tension - self.toe_tension) / self.linear_modulus


@dataclass(frozen=True)
class StrainLaw:
    """T(eps) (N) and W(eps) (N, strain energy per unit natural length) of the module docstring:
    toe tension (N), toe strain, curvature b_eps and modulus E_eps (N per unit strain)."""

    toe_tension: float
    toe_strain: float
    curvature: float
    modulus: float

    @cached_property
    def _span(self) -> float:
        return math.expm1(self.curvature * self.toe_strain)

    @cached_property
    def _toe_energy(self) -> float:
        return self.energy(self.toe_strain)

    def tension(self, strain: float) -> float:
        if strain <= 0.0:
            return 0.0
        if strain < self.toe_strain:
            return self.toe_tension * math.expm1(self.curvature * strain) / self._span
        return self.toe_tension + self.modulus * (strain - self.toe_strain)

    def energy(self, strain: float) -> float:
        """W(eps) = integral_0^eps T de, closed form."""
        if strain <= 0.0:
            return 0.0
        b = self.curvature
        if strain <= self.toe_strain:
            return self.toe_tension / self._span * (math.expm1(b * strain) / b - strain)
        over = strain - self.toe_strain
        return self._toe_energy + self.toe_tension * over + 0.5 * self.modulus * over * over

    def tension_and_energy(self, strain: float) -> tuple[float, float]:
        """`tension(strain)` and `energy(strain)` in one call, the same floats (the peel's
        balance reads both, several times a physics step; the two methods are the reference)."""
        if strain <= 0.0:
            return 0.0, 0.0
        t_toe, toe = self.toe_tension, self.toe_strain
        if strain < toe:
            b = self.curvature
            grown = math.expm1(b * strain)
            return t_toe * grown / self._span, t_toe / self._span * (grown / b - strain)
        over = strain - toe
        tension = t_toe + self.modulus * over
        if strain == toe:  # the toe's end: `energy` takes the toe's branch there
            return tension, self.energy(strain)
        return tension, self._toe_energy + t_toe * over + 0.5 * self.modulus * over * over

    def strain_for(self, tension: float) -> float:
        """Inverse of `tension`."""
        if tension <= 0.0:
            return 0.0
        if tension < self.toe_tension:
            return math.log1p(tension / self.toe_tension * self._span) / self.curvature
        return self.toe_strain + (tension - self.toe_tension) / self.modulus
