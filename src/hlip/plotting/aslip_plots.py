"""Plotting primitives for the aSLIP figures (seed Figs. 4(b) and 5).

Every function draws precomputed data on a given :class:`matplotlib.axes.Axes` and returns the artists it
created; none computes dynamics, creates a figure or calls ``show()``. Units: time [s], lengths [m],
forces [N], velocities [m/s].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from numpy.typing import ArrayLike

__all__ = [
    "plot_error_terms",
    "plot_gait_forces",
    "plot_gait_height",
    "plot_gait_legs",
    "plot_hlip_orbit",
    "plot_phase_segments",
    "plot_step_series",
    "plot_sweep",
    "plot_time_lapse",
    "plot_time_series",
]


def _domain_shading(ax: Axes, t_ssp: float, t_dsp: float) -> list[Artist]:
    return [ax.axvspan(t_ssp, t_ssp + t_dsp, color="0.9", lw=0, zorder=0)]


def plot_gait_legs(
    ax: Axes, t: ArrayLike, L0: ArrayLike, L1: ArrayLike, t_ssp: float, t_dsp: float
) -> list[Artist]:
    """Leg lengths of the optimized gait vs time (leg 0: SSP stance; leg 1: swing); DSP shaded."""
    arts = _domain_shading(ax, t_ssp, t_dsp)
    arts += ax.plot(t, L0, color="C0", label="$L_1$ (stance, then trailing)")
    arts += ax.plot(t, L1, color="C3", label="$L_2$ (swing, then leading)")
    ax.set_ylabel("leg length $L$ [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    arts.append(ax.legend(fontsize=7, loc="best"))
    return arts


def plot_gait_forces(
    ax: Axes, t: ArrayLike, F0: ArrayLike, F1: ArrayLike, t_ssp: float, t_dsp: float, mg: float
) -> list[Artist]:
    """Leg forces of the optimized gait vs time, with the weight ``m g`` for reference."""
    arts = _domain_shading(ax, t_ssp, t_dsp)
    arts += ax.plot(t, F0, color="C0", label="$F_1$")
    arts += ax.plot(t, F1, color="C3", label="$F_2$")
    arts.append(ax.axhline(mg, ls=":", color="0.4", lw=1.0, label="$m g$"))
    ax.set_ylabel("leg force $F$ [N]")
    ax.grid(True, lw=0.3, alpha=0.5)
    arts.append(ax.legend(fontsize=7, loc="best"))
    return arts


def plot_gait_height(
    ax: Axes, t: ArrayLike, z: ArrayLike, t_ssp: float, t_dsp: float, z0: float
) -> list[Artist]:
    """Mass height of the optimized gait vs time, with its mean ``z0`` (the H-LIP's height)."""
    arts = _domain_shading(ax, t_ssp, t_dsp)
    arts += ax.plot(t, z, color="k", label="$z$")
    arts.append(ax.axhline(z0, ls=":", color="0.4", lw=1.0, label=f"$z_0$ = {z0:.3f} m"))
    ax.set_xlabel("time in the step [s] (shaded: DSP)")
    ax.set_ylabel("mass height $z$ [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    arts.append(ax.legend(fontsize=7, loc="best"))
    return arts


def plot_phase_segments(
    ax: Axes,
    segments: Sequence[tuple[ArrayLike, ArrayLike]],
    color: str,
    label: str | None = None,
    lw: float = 0.8,
) -> list[Artist]:
    """SSP segments of a walk in the plane (x - stance foot, x_dot); one label for all."""
    arts: list[Artist] = []
    for i, (x, v) in enumerate(segments):
        arts += ax.plot(x, v, color=color, lw=lw, label=label if i == 0 else None)
    return arts


def plot_hlip_orbit(
    ax: Axes, segments: Sequence[tuple[ArrayLike, ArrayLike]], label: str | None = None
) -> list[Artist]:
    """The H-LIP's desired orbit (SSP arcs, black) and its boundary points."""
    arts: list[Artist] = []
    for i, (x, v) in enumerate(segments):
        arts += ax.plot(x, v, color="k", lw=1.6, label=label if i == 0 else None, zorder=3)
        xa, va = np.asarray(x), np.asarray(v)
        arts += ax.plot([xa[0], xa[-1]], [va[0], va[-1]], "ko", ms=3, zorder=4)
    return arts


def plot_time_series(
    ax: Axes,
    t: ArrayLike,
    y: ArrayLike,
    *,
    color: str,
    label: str | None = None,
    ylabel: str | None = None,
    ls: str = "-",
    lw: float = 0.9,
) -> list[Artist]:
    """One time series."""
    arts: list[Artist] = list(ax.plot(t, y, color=color, label=label, ls=ls, lw=lw))
    if ylabel:
        ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3, alpha=0.5)
    return arts


def plot_step_series(
    ax: Axes,
    k: ArrayLike,
    y: ArrayLike,
    *,
    color: str,
    label: str | None = None,
    ylabel: str | None = None,
    marker: str = "o",
) -> list[Artist]:
    """A per-step quantity vs step index (markers joined by thin lines)."""
    arts: list[Artist] = list(ax.plot(k, y, marker=marker, ms=3, lw=0.7, color=color, label=label))
    if ylabel:
        ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3, alpha=0.5)
    return arts


def plot_sweep(
    ax: Axes,
    v: ArrayLike,
    y: ArrayLike,
    *,
    ylabel: str,
    color: str = "C0",
    band: tuple[float, float] | None = None,
    label: str | None = None,
) -> list[Artist]:
    """A converged quantity vs the commanded velocity; ``band`` shades an admissible range."""
    arts: list[Artist] = []
    if band is not None:
        arts.append(ax.axhspan(band[0], band[1], color="0.92", lw=0, zorder=0))
    arts += ax.plot(v, y, "o-", color=color, ms=4, lw=1.0, label=label)
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3, alpha=0.5)
    return arts


def plot_error_terms(
    ax: Axes,
    v: ArrayLike,
    terms: dict[str, ArrayLike],
    measured: ArrayLike,
    *,
    title: str | None = None,
) -> list[Artist]:
    """Velocity-error contributions [%] of the step-to-step mismatch terms vs the commanded velocity
    ``v`` [m/s] (one line per entry of ``terms``), their sum (dashed) and the measured error (black
    markers)."""
    va = np.asarray(v, float)
    arts: list[Artist] = [ax.axhline(0.0, color="k", lw=0.6)]
    total = np.zeros_like(va)
    for i, (name, y) in enumerate(terms.items()):
        ya = np.asarray(y, float)
        total = total + ya
        arts += ax.plot(va, ya, "o-", ms=3, lw=0.9, color=f"C{i}", label=name)
    arts += ax.plot(va, total, "--", lw=1.0, color="0.4", label="sum (first order)")
    arts += ax.plot(va, np.asarray(measured, float), "ks", ms=4, mfc="none", label="measured")
    ax.set_xlabel("$v^d$ [m/s]")
    ax.set_ylabel("velocity error [%]")
    ax.grid(True, lw=0.3, alpha=0.5)
    if title:
        ax.set_title(title, fontsize=8)
    return arts


def plot_time_lapse(
    ax: Axes, mass: ArrayLike, feet: ArrayLike, contact: ArrayLike, swing_tip: ArrayLike, *, color: str = "C0"
) -> list[Artist]:
    """Stick figures: mass positions ``mass`` (n x 2), foot positions ``feet`` (n x 2, on the ground),
    ``contact`` (n x 2 flags) and the swing foot tip ``swing_tip`` (n x 2, NaN in DSP)."""
    m, f, c, sw = (np.asarray(a, float) for a in (mass, feet, contact, swing_tip))
    arts: list[Artist] = []
    n = len(m)
    for k in range(n):
        alpha = 0.25 + 0.75 * (k + 1) / n
        for i in range(2):
            if c[k, i]:
                arts += ax.plot([f[k, i], m[k, 0]], [0.0, m[k, 1]], color=color, lw=0.8, alpha=alpha)
        if np.all(np.isfinite(sw[k])):
            arts += ax.plot([sw[k, 0], m[k, 0]], [sw[k, 1], m[k, 1]], color="0.5", lw=0.6, alpha=alpha)
        arts += ax.plot([m[k, 0]], [m[k, 1]], "o", color=color, ms=3, alpha=alpha)
    arts.append(ax.axhline(0.0, color="k", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    return arts
