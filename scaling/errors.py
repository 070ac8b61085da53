"""Exceptions of the scaling package."""

from core.config import ConfigError


class ScalingError(ValueError):
    """Scaling parameters that break a law's definition (a negative gain, a zero limit...)."""


# A malformed `scaling:` section: the project's one config error, under this package's name.
ScalingConfigError = ConfigError
