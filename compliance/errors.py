"""Exceptions raised by the compliance package."""

from core.config import ConfigError as _ConfigError


class FixtureError(ValueError):
    """A fixture was constructed with parameters that break its definition."""


class ActiveGainError(FixtureError):
    """A gain would inject energy (positive stiffness or damping) without `allow_active`."""


# A fixture config file is malformed: the project's one config error (file, key path, value,
# what was expected), under the name this package has always exported.
ConfigError = _ConfigError
