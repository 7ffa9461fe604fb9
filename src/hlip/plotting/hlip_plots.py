"""Plotting primitives for the H-LIP figures (seed Figs. 2 and 3).

Every function draws precomputed data on a given :class:`matplotlib.axes.Axes` and returns the artists
it created; none of them computes dynamics, creates a figure or calls ``show()``. The experiments in
:mod:`hlip.experiments.hlip_figures` build figures with :class:`matplotlib.figure.Figure` directly, so
they render with the Agg canvas whatever the interactive backend is.

Conventions: phase-plane axes are ``x`` = COM minus stance foot [m] against ``xdot`` [m/s]; SSP arcs are
solid, the jumps between consecutive SSPs (DSP + support switch, seed Eqs. 1, 2, 4) dashed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.patches import Patch
from numpy.typing import ArrayLike

__all__ = [
    "E_NEGATIVE_COLOR",
    "E_POSITIVE_COLOR",
    "Curve",
    "energy_legend_handles",
    "plot_energy_regions",
    "plot_hybrid_orbit",
    "plot_markers",
    "plot_orbital_lines",
    "plot_phase_curves",
    "plot_pre_impact_series",
    "style_phase_axes",
]

E_POSITIVE_COLOR = "#d9e8f5"
E_NEGATIVE_COLOR = "#f7e3d4"

Curve = tuple[ArrayLike, ArrayLike]


def style_phase_axes(ax: Axes, *, title: str | None = None) -> None:
    """Axis labels with units, a light grid and the origin lines of a phase plane."""
    ax.set_xlabel(r"$x$ (COM $-$ stance foot) [m]")
    ax.set_ylabel(r"$\dot{x}$ [m/s]")
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.axvline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    if title:
        ax.set_title(title)


def plot_energy_regions(
    ax: Axes, lam: float, xlim: tuple[float, float], vlim: tuple[float, float], *, n: int = 201
) -> list[Artist]:
    """Shade the E > 0 and E < 0 regions of ``E = xdot^2 - lam^2 x^2`` (seed Eq. 5) and draw the
    asymptotes ``xdot = +-lam x`` [lam in 1/s] over the box ``xlim`` [m] x ``vlim`` [m/s]."""
    xs = np.linspace(*xlim, n)
    vs = np.linspace(*vlim, n)
    X, V = np.meshgrid(xs, vs)
    E = V**2 - lam**2 * X**2
    cs = ax.contourf(
        X, V, np.sign(E), levels=[-1.5, 0.0, 1.5], colors=[E_NEGATIVE_COLOR, E_POSITIVE_COLOR], zorder=0
    )
    artists: list[Artist] = [cs]
    xa = np.array(xlim)
    (up,) = ax.plot(
        xa, lam * xa, color="k", linewidth=1.6, linestyle="-", label=r"asymptotes $\dot{x}=\pm\lambda x$"
    )
    (down,) = ax.plot(xa, -lam * xa, color="k", linewidth=1.6, linestyle="-")
    artists += [up, down]
    ax.set_xlim(*xlim)
    ax.set_ylim(*vlim)
    return artists


def energy_legend_handles() -> list[Artist]:
    """Proxy patches naming the two shaded energy regions (for ``ax.legend(handles=...)``)."""
    return [
        Patch(facecolor=E_POSITIVE_COLOR, edgecolor="0.5", label=r"$E>0$"),
        Patch(facecolor=E_NEGATIVE_COLOR, edgecolor="0.5", label=r"$E<0$"),
    ]


def plot_orbital_lines(
    ax: Axes,
    slope: float,
    offset: float,
    xlim: tuple[float, float],
    *,
    color: str = "0.3",
    label: str | None = None,
    linestyle: str = ":",
    linewidth: float = 1.2,
) -> list[Artist]:
    """The orbital lines of characteristics ``xdot = +-slope x + offset`` (seed Theorems 1.1, 1.2)."""
    xa = np.array(xlim)
    (pre,) = ax.plot(
        xa, slope * xa + offset, color=color, linestyle=linestyle, linewidth=linewidth, label=label
    )
    (post,) = ax.plot(xa, -slope * xa + offset, color=color, linestyle=linestyle, linewidth=linewidth)
    return [pre, post]


def plot_phase_curves(
    ax: Axes,
    curves: Sequence[Curve],
    *,
    color: str | None = None,
    linestyle: str = "-",
    linewidth: float = 1.0,
    alpha: float = 1.0,
    label: str | None = None,
) -> list[Artist]:
    """Draw each ``(x, xdot)`` curve; only the first one carries ``label``."""
    artists: list[Artist] = []
    for i, (x, v) in enumerate(curves):
        (line,) = ax.plot(
            np.asarray(x),
            np.asarray(v),
            color=color,
            linestyle=linestyle,
            linewidth=linewidth,
            alpha=alpha,
            label=label if i == 0 else None,
        )
        artists.append(line)
    return artists


def plot_hybrid_orbit(
    ax: Axes,
    arcs: Sequence[Curve],
    jumps: Sequence[Curve],
    *,
    color: str,
    label: str | None = None,
    linewidth: float = 1.6,
    alpha: float = 1.0,
) -> list[Artist]:
    """An H-LIP (orbit) trajectory in the phase plane: SSP ``arcs`` solid, ``jumps`` dashed."""
    artists = plot_phase_curves(ax, arcs, color=color, linewidth=linewidth, alpha=alpha, label=label)
    artists += plot_phase_curves(
        ax, jumps, color=color, linestyle="--", linewidth=0.9 * linewidth, alpha=alpha
    )
    return artists


def plot_markers(
    ax: Axes,
    x: ArrayLike,
    v: ArrayLike,
    *,
    color: str,
    marker: str = "o",
    size: float = 28.0,
    label: str | None = None,
    zorder: float = 5.0,
) -> list[Artist]:
    """Scatter markers at the states ``(x, v)`` (e.g. initial or pre-impact states)."""
    sc = ax.scatter(
        np.asarray(x),
        np.asarray(v),
        s=size,
        color=color,
        marker=marker,
        label=label,
        zorder=zorder,
        edgecolors="k",
        linewidths=0.5,
    )
    return [sc]


def plot_pre_impact_series(
    ax_x: Axes,
    ax_v: Axes,
    step: ArrayLike,
    x: ArrayLike,
    v: ArrayLike,
    *,
    label: str,
    color: str | None = None,
    linestyle: str = "-",
    marker: str = "o",
) -> list[Artist]:
    """Pre-impact position [m] on ``ax_x`` and velocity [m/s] on ``ax_v`` against the step index."""
    (lx,) = ax_x.plot(
        np.asarray(step),
        np.asarray(x),
        color=color,
        linestyle=linestyle,
        marker=marker,
        markersize=3.5,
        linewidth=1.2,
        label=label,
    )
    (lv,) = ax_v.plot(
        np.asarray(step),
        np.asarray(v),
        color=lx.get_color(),
        linestyle=linestyle,
        marker=marker,
        markersize=3.5,
        linewidth=1.2,
        label=label,
    )
    ax_x.set_ylabel(r"$x^{-}_{\mathrm{SSP}}$ [m]")
    ax_v.set_ylabel(r"$\dot{x}^{-}_{\mathrm{SSP}}$ [m/s]")
    ax_v.set_xlabel("step $k$")
    for ax in (ax_x, ax_v):
        ax.grid(True, linewidth=0.3, alpha=0.5)
    return [lx, lv]
