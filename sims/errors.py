"""Exceptions of the sims package (a leaf: its own classes, the project's message format)."""


class SimError(ValueError):
    """Simulation parameters that break a model's definition."""


class SimConfigError(ValueError):
    def __init__(self, file: str, key: str, value: object, expected: str) -> None:
        self.file, self.key, self.value, self.expected = file, key, value, expected
        super().__init__(f"{file}: {key}: got {value!r}, expected {expected}")
