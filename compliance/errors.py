"""Exceptions raised by the compliance package."""


class FixtureError(ValueError):
    """A fixture was constructed with parameters that break its definition."""


class ActiveGainError(FixtureError):
    """A gain would inject energy (positive stiffness or damping) without `allow_active`."""


class ConfigError(ValueError):
    """A fixture config file is malformed.

    The message names the file, the key path (e.g. ``fixtures[2].stiffness.negative``), the value
    found and what was expected, so that the user can fix the file without reading our code.
    """

    def __init__(self, file: str, key: str, value: object, expected: str) -> None:
        self.file = file
        self.key = key
        self.value = value
        self.expected = expected
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{file}: {key}: got {shown}, expected {expected}")
