"""Plotting primitive of sweep reports: the pass map (one marker per case, coloured by its status;
optionally an arrow from each case's commanded point to its achieved one).

The function draws precomputed data on a given :class:`matplotlib.axes.Axes` and returns the artists
it created; it runs nothing and creates no figure. The data come from
:func:`hlip.sweep.report.pass_map_panels` (the varied numeric values of each case as x and y).
"""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.artist import Artist
from matplotlib.axes import Axes

__all__ = ["STATUS_STYLE", "plot_pass_map"]

# status -> (colour, marker)
STATUS_STYLE: dict[str, tuple[str, str]] = {
    "pass": ("#2ca02c", "o"),
    "miss": ("#ff7f0e", "s"),
    "fall": ("#d62728", "X"),
    "error": ("#7f7f7f", "D"),
    "timeout": ("#9467bd", "v"),
}


def plot_pass_map(
    ax: Axes,
    points: Sequence[tuple[float, float, str]],
    *,
    achieved: Sequence[tuple[float, float] | None] | None = None,
    xlabel: str = "",
    ylabel: str = "",
    title: str = "",
    legend: bool = True,
) -> list[Artist]:
    """Draw ``points`` = ``(x, y, status)`` as markers styled by :data:`STATUS_STYLE` (unknown
    statuses in black). Axis labels carry the varied keys (their units are the config's).

    ``achieved`` (one entry per point, or None): where the case ended up in the same plane, e.g. the
    final velocity [m/s] of a commanded one; each non-None entry is an arrow from the point to it,
    in the point's status colour, with a small open circle at its head."""
    artists: list[Artist] = []
    if achieved is not None:
        if len(achieved) != len(points):
            raise ValueError(f"achieved has {len(achieved)} entries, points {len(points)}")
        for (x, y, status), end in zip(points, achieved, strict=True):
            if end is None:
                continue
            color = STATUS_STYLE.get(status, ("k", "."))[0]
            artists.append(
                ax.annotate(
                    "",
                    xy=end,
                    xytext=(x, y),
                    arrowprops={"arrowstyle": "->", "color": color, "lw": 1.0, "alpha": 0.8},
                )
            )
            artists.append(ax.scatter([end[0]], [end[1]], s=14, facecolors="none", edgecolors=color))
    statuses = list(STATUS_STYLE) + sorted({p[2] for p in points} - set(STATUS_STYLE))
    for status in statuses:
        color, marker = STATUS_STYLE.get(status, ("k", "."))
        xs = [p[0] for p in points if p[2] == status]
        ys = [p[1] for p in points if p[2] == status]
        if xs:
            artists.append(ax.scatter(xs, ys, c=color, marker=marker, s=42, label=f"{status} ({len(xs)})"))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if legend and artists:
        ax.legend(fontsize=7, loc="best")
    return artists
