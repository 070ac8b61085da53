"""The plot channels: the quantities the trace's layout (teleop/blueprint.py) draws, in the units
its views are labelled with, one quantity per entity, derived per chunk from the recorded
channels (which keep their SI values: the reference traces pin them bit for bit).

| entity | from | value |
|---|---|---|
| `plots/force_mN` | `tip/force_sensed`, `tip/force_filtered`, `tissue/force` | their norms x 1e3 (mN) |
|  | `scaling/force_limit` | x 1e3 (mN; the limit held to; NaN without one): the 4th column |
| `plots/peel/length_mm` | `tissue/peel` column 0 | x 1e3 (mm) |
| `plots/peel/tension_mN` | `tissue/peel` column 2 | x 1e3 (mN) |
| `plots/contact/depth_mm` | `tissue/contact` column 0 | x 1e3 (mm, > 0 inside) |
| `plots/contact/force_mN` | `tissue/contact` column 1 | x 1e3 (mN) |
| `plots/substrate/depth_mm`, `_/force_mN` | `tissue/substrate` (a membrane's) columns 0, 1 | as a contact's |
| `plots/<name>/<record>/...` | `tissue/<name>/<record>` (a named layer) | as its record's |
| `plots/path/distance_mm` | `task/path_distance` | x 1e3 (mm; by the writer, `PATH_OUTPUTS`) |
| `plots/clearance/shaft_mm` | `controller/clearance` | x 1e3 (mm) |
| `plots/teleop/master_mm` | `master/position` | x 1e3 (mm, 3 columns) |
| `plots/teleop/slave_in_master_mm` | `mapping/slave_in_master` | x 1e3 (mm, 3 columns) |
| `plots/teleop/gap_um` | both above | \\|master - slave\\| x 1e6 (um) |

The four force columns (drawn in this order: the noisy sensed norm under the others, the limit
on top) share one entity: a channel's every row carries its own tick and time
columns in the file, so one entity of four columns costs about half the bytes of four of one.
A chunk's part is a few numpy operations on its rows (tens of microseconds for 250 rows). The
path distance and its plot are the writer process's (teleop/trace_derived.py): a KD-tree query a
row is too costly for the loop.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from teleop.trace_derived import Output

MN, MM, UM = 1e3, 1e3, 1e6  # from N to mN, from m to mm and um


@dataclass(frozen=True)
class Series:
    """Columns of a plot channel: `count` columns of `source` from `first` (less those of
    `minus`, when given), or their norm (one column) when `norm`."""

    source: str
    first: int = 0
    count: int = 1
    norm: bool = False
    minus: str | None = None

    @property
    def width(self) -> int:
        return 1 if self.norm else self.count

    @property
    def sources(self) -> tuple[str, ...]:
        return (self.source,) if self.minus is None else (self.source, self.minus)


def norm3(source: str, minus: str | None = None) -> Series:
    return Series(source, 0, 3, norm=True, minus=minus)


@dataclass(frozen=True)
class PlotChannel:
    """`entity` = `factor` x its `series` side by side, named `names` in the legend."""

    entity: str
    series: tuple[Series, ...]
    factor: float
    names: tuple[str, ...]

    @property
    def width(self) -> int:
        return sum(series.width for series in self.series)


FORCE = PlotChannel(
    "plots/force_mN",
    (
        norm3("tip/force_sensed"),
        norm3("tip/force_filtered"),
        norm3("tissue/force"),
        Series("scaling/force_limit"),
    ),
    MN,
    ("sensed |F| [mN]", "filtered |F| [mN]", "tissue |F| [mN]", "limit [mN]"),
)
PEEL = (
    PlotChannel("plots/peel/length_mm", (Series("tissue/peel", 0),), MM, ("peeled length [mm]",)),
    PlotChannel("plots/peel/tension_mN", (Series("tissue/peel", 2),), MN, ("flap tension [mN]",)),
)
CONTACT = (
    PlotChannel("plots/contact/depth_mm", (Series("tissue/contact", 0),), MM, ("penetration depth [mm]",)),
    PlotChannel("plots/contact/force_mN", (Series("tissue/contact", 1),), MN, ("normal force [mN]",)),
)
# The tip's distance to a guided path, and its plot: derived by the writer (teleop/trace_derived.py).
PATH = (PlotChannel("plots/path/distance_mm", (Series("task/path_distance"),), MM, ("tip to path [mm]",)),)
PATH_OUTPUTS = (
    Output("task/path_distance", 1.0, ("tip to path [m]",)),
    Output(PATH[0].entity, PATH[0].factor, PATH[0].names),
)
CLEARANCE = (
    PlotChannel(
        "plots/clearance/shaft_mm", (Series("controller/clearance"),), MM, ("shaft to anatomy [mm]",)
    ),
)
TELEOP = (
    PlotChannel(
        "plots/teleop/master_mm", (Series("master/position", 0, 3),), MM, ("master x", "master y", "master z")
    ),
    PlotChannel(
        "plots/teleop/slave_in_master_mm",
        (Series("mapping/slave_in_master", 0, 3),),
        MM,
        ("slave x", "slave y", "slave z"),
    ),
    PlotChannel(
        "plots/teleop/gap_um",
        (norm3("master/position", minus="mapping/slave_in_master"),),
        UM,
        ("|master - slave| [um]",),
    ),
)
# A tissue's record -> its plots: `tissue/<record>` (or `tissue/<name>/<record>`) -> the
# plots above under `plots/<record>/` (or `plots/<name>/<record>/`); a substrate's as a contact's.
TISSUE_PLOTS = {"peel": PEEL, "contact": CONTACT, "substrate": CONTACT}


def tissue_plots(channel: str) -> tuple[PlotChannel, ...]:
    """The plots of the tissue record at `channel` (none for a record without plots)."""
    record = channel.rsplit("/", 1)[-1]
    template = TISSUE_PLOTS.get(record, ())
    if channel == f"tissue/{record}" and record != "substrate":
        return template  # today's one tissue: the names as before layers
    stem = "plots/" + channel.removeprefix("tissue/")
    return tuple(
        PlotChannel(
            f"{stem}/{plot.entity.rsplit('/', 1)[-1]}",
            tuple(dataclasses.replace(series, source=channel) for series in plot.series),
            plot.factor,
            plot.names,
        )
        for plot in template
    )


def plot_channels(
    tissue_channels: Sequence[str] | str | None, clearance: bool, teleop: bool
) -> tuple[PlotChannel, ...]:
    """The plots the loop's process derives: the force norms and the limit always; each tissue
    record's (`tissue_channels`, the trace entities of the session's tissues: one, or None for
    none, as before layers); the clearance's with anatomy boundaries; the master's and the gap
    in teleoperation (a guided path's: `PATH_OUTPUTS`, by the writer)."""
    if tissue_channels is None or isinstance(tissue_channels, str):
        tissue_channels = () if tissue_channels is None else (tissue_channels,)
    return (
        FORCE,
        *(plot for channel in tissue_channels for plot in tissue_plots(channel)),
        *(CLEARANCE if clearance else ()),
        *(TELEOP if teleop else ()),
    )


class PlotDerivation:
    """Fills the plot channels' first `rows` rows of a chunk from the recorded channels'
    (`channels`: entity -> ring, the recorder's). The rings are bound at the first chunk (a
    master's channels are added after this is made); a series whose sources are missing then
    stays NaN. Each series is one to four ufuncs writing into the plot's ring (no copies):
    about 2-4 us each for 250 rows."""

    def __init__(self, plots: tuple[PlotChannel, ...], channels: Mapping[str, np.ndarray]) -> None:
        self.plots, self.channels = plots, channels
        self.bound: list[tuple] | None = None

    def _bind(self) -> list[tuple]:
        """(series, its source columns, those of `minus` or None, its output columns, factor)."""
        bound, channels = [], self.channels
        for plot in self.plots:
            start = 0
            for series in plot.series:
                columns = slice(series.first, series.first + series.count)
                if all(source in channels for source in series.sources):
                    minus = None if series.minus is None else channels[series.minus][:, columns]
                    out = channels[plot.entity][:, start : start + series.width]
                    bound.append((series.norm, channels[series.source][:, columns], minus, out, plot.factor))
                start += series.width
        return bound

    def __call__(self, rows: int) -> None:
        if self.bound is None:
            self.bound = self._bind()
        for norm, source, minus, out, factor in self.bound:
            values = source[:rows] if minus is None else np.subtract(source[:rows], minus[:rows])
            if norm:
                column = out[:rows, 0]
                np.einsum("ij,ij->i", values, values, out=column)
                np.sqrt(column, out=column)
                column *= factor
            else:
                np.multiply(values, factor, out=out[:rows])
