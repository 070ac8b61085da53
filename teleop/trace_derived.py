"""Channels the trace's writer process derives from the rows it is sent, instead of the loop.

A derivation that costs more than a few microseconds a tick runs in the writer
(teleop/trace_writer.py), on the other core: the skull's tip-to-path distance (a KD-tree query
per row against the wire's 399 segments) cost the loop about 2 us a tick there, as much as the
rest of its trace together (docs/traces.md, "Derived in the writer"). The run's process
declares it with `TraceRecorder.writer_channel`; it travels in the layout as JSON and the
writer appends its entities to each chunk's batch, so the file holds it as it holds any
channel (`read_trace`), and `keep=True` copies do not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Output:
    """One entity a derivation writes: `factor` x its value, legend `names`."""

    entity: str
    factor: float
    names: tuple[str, ...]


@dataclass(frozen=True)
class PathDistance:
    """The distance (m, x each output's factor) from `source` (a (N, 3) position channel, m) to
    the nearest of `paths` (polylines, (M >= 2, 3) vertices, m): `task/path_distance` and its
    plot in mm."""

    source: str
    paths: tuple[tuple[tuple[float, float, float], ...], ...]
    outputs: tuple[Output, ...]

    KIND = "path_distance"

    @classmethod
    def of(cls, source: str, paths, outputs: tuple[Output, ...]) -> PathDistance:
        """From polylines given as arrays; each is checked here, in the run's process, before the
        run (the writer builds their KD-trees)."""
        from core.polyline import polyline_segments

        for path in paths:
            polyline_segments(path)  # raises ValueError on a bad polyline
        vertices = tuple(tuple(tuple(float(v) for v in row) for row in np.asarray(p)) for p in paths)
        return cls(source, vertices, outputs)

    @property
    def sources(self) -> tuple[str, ...]:
        return (self.source,)

    def to_json(self) -> dict:
        outputs = [[o.entity, o.factor, list(o.names)] for o in self.outputs]
        return {"kind": self.KIND, "source": self.source, "paths": self.paths, "outputs": outputs}

    @classmethod
    def from_json(cls, value: dict) -> PathDistance:
        paths = tuple(tuple(tuple(row) for row in path) for path in value["paths"])
        outputs = tuple(Output(str(e), float(f), tuple(n)) for e, f, n in value["outputs"])
        return cls(str(value["source"]), paths, outputs)

    def calculator(self) -> PathCalculator:
        return PathCalculator(self)


class PathCalculator:
    """The writer's side of `PathDistance`: the paths' KD-trees built once."""

    def __init__(self, derivation: PathDistance) -> None:
        from core.polyline import PolylineDistance

        self.derivation = derivation
        self.distances = [PolylineDistance(np.array(path)) for path in derivation.paths]

    def __call__(self, blocks: list[np.ndarray]) -> list[np.ndarray]:
        """Each output's (rows, 1) values for the source's rows (`blocks[0]`, (rows, 3))."""
        tips = blocks[0]
        nearest = np.min([distance(tips) for distance in self.distances], axis=0)[:, None]
        return [nearest * output.factor for output in self.derivation.outputs]


KINDS = {PathDistance.KIND: PathDistance}
