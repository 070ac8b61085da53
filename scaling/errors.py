"""Exceptions of the scaling package.

The message format of ScalingConfigError matches compliance.ConfigError (file: key: got value,
expected ...); the class is our own because a leaf package imports no other package.
"""


class ScalingError(ValueError):
    """Scaling parameters that break a law's definition (a negative gain, a zero limit...)."""


class ScalingConfigError(ValueError):
    def __init__(self, file: str, key: str, value: object, expected: str) -> None:
        self.file, self.key, self.value, self.expected = file, key, value, expected
        super().__init__(f"{file}: {key}: got {value!r}, expected {expected}")
