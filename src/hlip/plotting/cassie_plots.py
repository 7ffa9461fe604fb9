"""Plotting primitives for the Cassie walking figure (seed Fig. 6 (a)-(e)).

Every function draws precomputed data on a given :class:`matplotlib.axes.Axes` and returns the artists
it created; none of them runs a simulation, creates a figure or calls ``show()``. The data come from
:mod:`hlip.experiments.cassie_figures` (which turns a :class:`~hlip.sim.walk.WalkLog` into arrays).

Conventions (SI units): phase planes show the COM position relative to the stance foot [m] against
the COM velocity [m/s]; the robot's curves are split at the support switches (one segment per step,
SSP and the following DSP), the H-LIP orbit of the same commanded velocity is drawn in black (SSP
arcs and DSP segments solid, the support-switch jumps dashed). Per-step panels use the step index
(support switches counted from the first one) on the x axis.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from numpy.typing import ArrayLike

__all__ = [
    "DSP_COLOR",
    "SSP_COLOR",
    "plot_domain_durations",
    "plot_orbit",
    "plot_phase_segments",
    "plot_positions",
    "plot_push_bars",
    "plot_step_sizes",
    "plot_velocities",
    "style_cassie_phase_axes",
]

SSP_COLOR = "#d62728"  # red, seed Fig. 6(d)
DSP_COLOR = "#1f77b4"  # blue, seed Fig. 6(d)
ORBIT_COLOR = "k"

Segment = tuple[ArrayLike, ArrayLike]


def style_cassie_phase_axes(ax: Axes, plane: str, *, title: str | None = None) -> None:
    """Axis labels with units for the ``"sagittal"`` (x) or ``"coronal"`` (y) phase plane."""
    c = "x" if plane == "sagittal" else "y"
    ax.set_xlabel(rf"${c}$ (COM $-$ stance foot) [m]")
    ax.set_ylabel(rf"$\dot{{{c}}}$ [m/s]")
    ax.axhline(0.0, color="0.7", linewidth=0.5, zorder=0)
    ax.axvline(0.0, color="0.7", linewidth=0.5, zorder=0)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    if title:
        ax.set_title(title, fontsize=9)


def plot_phase_segments(
    ax: Axes,
    segments: Sequence[Segment],
    *,
    color: str = "#2ca02c",
    linewidth: float = 0.9,
    alpha: float = 0.8,
    label: str | None = None,
    fade: bool = True,
) -> list[Artist]:
    """The robot's phase curves, one line per step (position [m], velocity [m/s] arrays).

    With ``fade`` the early steps are drawn lighter (alpha rising linearly from 0.25 * ``alpha`` to
    ``alpha``), so the convergence onto the orbit reads from light to dark.
    """
    artists: list[Artist] = []
    n = len(segments)
    for i, (x, v) in enumerate(segments):
        a = alpha * (0.25 + 0.75 * i / max(n - 1, 1)) if fade else alpha
        (line,) = ax.plot(
            np.asarray(x, float),
            np.asarray(v, float),
            color=color,
            linewidth=linewidth,
            alpha=a,
            label=label if i == n - 1 else None,
        )
        artists.append(line)
    return artists


def plot_orbit(
    ax: Axes,
    continuous: Sequence[Segment],
    jumps: Sequence[Segment] = (),
    *,
    linewidth: float = 2.2,
    label: str | None = "H-LIP orbit",
) -> list[Artist]:
    """The H-LIP orbit in black: ``continuous`` pieces (SSP arcs, DSP segments) solid, ``jumps``
    (support switches, the position jumps by the step length) dashed."""
    artists: list[Artist] = []
    for i, (x, v) in enumerate(continuous):
        (line,) = ax.plot(
            np.asarray(x, float),
            np.asarray(v, float),
            color=ORBIT_COLOR,
            linewidth=linewidth,
            label=label if i == 0 else None,
            zorder=3,
        )
        artists.append(line)
    for x, v in jumps:
        (line,) = ax.plot(
            np.asarray(x, float),
            np.asarray(v, float),
            color=ORBIT_COLOR,
            linewidth=0.8 * linewidth,
            linestyle="--",
            zorder=3,
        )
        artists.append(line)
    return artists


def plot_velocities(
    ax: Axes,
    t_s: ArrayLike,
    velocity_m_s: ArrayLike,
    command_m_s: ArrayLike,
    *,
    labels: tuple[str, str] = (r"$\dot{x}$", r"$\dot{y}$"),
    colors: tuple[str, str] = ("#1f77b4", "#ff7f0e"),
) -> list[Artist]:
    """COM velocities vx, vy [m/s] against time [s] (``velocity_m_s`` of shape (N, 2)) and the
    commanded velocities (same shape, dashed)."""
    t = np.asarray(t_s, float)
    v = np.asarray(velocity_m_s, float)
    c = np.asarray(command_m_s, float)
    artists: list[Artist] = []
    for k in range(2):
        (a,) = ax.plot(t, v[:, k], color=colors[k], linewidth=0.9, label=labels[k])
        (b,) = ax.plot(
            t, c[:, k], color=colors[k], linewidth=1.4, linestyle="--", label=f"{labels[k]} command"
        )
        artists += [a, b]
    ax.set_xlabel("time [s]")
    ax.set_ylabel("COM velocity [m/s]")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    return artists


def plot_positions(
    ax: Axes,
    t_s: ArrayLike,
    position_m: ArrayLike,
    *,
    labels: tuple[str, str] = (r"$x$", r"$y$"),
    colors: tuple[str, str] = ("#1f77b4", "#ff7f0e"),
) -> list[Artist]:
    """COM positions x, y [m] (world frame, ``position_m`` of shape (N, 2)) against time [s]."""
    t = np.asarray(t_s, float)
    p = np.asarray(position_m, float)
    artists: list[Artist] = []
    for k in range(2):
        (a,) = ax.plot(t, p[:, k], color=colors[k], linewidth=1.0, label=labels[k])
        artists.append(a)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("COM position [m]")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    return artists


def plot_domain_durations(
    ax: Axes,
    step_index: ArrayLike,
    t_ssp_s: ArrayLike,
    t_dsp_s: ArrayLike,
    *,
    nominal_ssp_s: float | None = None,
    nominal_dsp_s: float | None = None,
) -> list[Artist]:
    """Measured T_SSP (red) and T_DSP (blue) [s] per step, with the nominal values (dotted)."""
    k = np.asarray(step_index, float)
    artists: list[Artist] = []
    (a,) = ax.plot(
        k,
        np.asarray(t_ssp_s, float),
        "o-",
        color=SSP_COLOR,
        markersize=2.5,
        linewidth=0.9,
        label=r"$T_\mathrm{SSP}$",
    )
    (b,) = ax.plot(
        k,
        np.asarray(t_dsp_s, float),
        "s-",
        color=DSP_COLOR,
        markersize=2.5,
        linewidth=0.9,
        label=r"$T_\mathrm{DSP}$",
    )
    artists += [a, b]
    for value, color in ((nominal_ssp_s, SSP_COLOR), (nominal_dsp_s, DSP_COLOR)):
        if value is not None:
            artists.append(ax.axhline(value, color=color, linestyle=":", linewidth=1.0, alpha=0.8))
    ax.set_xlabel("step")
    ax.set_ylabel("duration [s]")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    return artists


def plot_step_sizes(
    ax: Axes,
    step_index: ArrayLike,
    step_length_m: ArrayLike,
    step_width_m: ArrayLike,
    target_length_m: ArrayLike | None = None,
    target_width_m: ArrayLike | None = None,
    *,
    colors: tuple[str, str] = ("#1f77b4", "#ff7f0e"),
) -> list[Artist]:
    """Realised step length (x) and step width (y) [m] per step (new stance foot minus old), with the
    H-LIP orbit's targets (black markers on dashed lines) where given."""
    k = np.asarray(step_index, float)
    artists: list[Artist] = []
    (a,) = ax.plot(
        k,
        np.asarray(step_length_m, float),
        "o-",
        color=colors[0],
        markersize=2.5,
        linewidth=0.9,
        label="step length (x)",
    )
    (b,) = ax.plot(
        k,
        np.asarray(step_width_m, float),
        "s-",
        color=colors[1],
        markersize=2.5,
        linewidth=0.9,
        label="step width (y)",
    )
    artists += [a, b]
    for target, color, marker in ((target_length_m, colors[0], "o"), (target_width_m, colors[1], "s")):
        if target is not None:
            (c,) = ax.plot(
                k,
                np.asarray(target, float),
                marker=marker,
                linestyle="--",
                color="k",
                markerfacecolor="none",
                markeredgecolor=color,
                markersize=3.5,
                linewidth=0.7,
            )
            artists.append(c)
    if target_length_m is not None or target_width_m is not None:
        artists[-1].set_label("H-LIP orbit")
    ax.set_xlabel("step")
    ax.set_ylabel("step size [m]")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    return artists


def plot_push_bars(
    ax: Axes, results: Sequence[Mapping[str, Any]], directions: Sequence[str], *, pulse_s: float = 0.1
) -> list[Artist]:
    """Grouped bars: largest surviving push [N] per composition (groups) and direction (bars), from
    result dicts with ``composition``, ``direction``, ``max_survived_n`` [N] and ``censored``;
    censored values (``max_n`` survived) are hatched and marked with ">=". Returns the bar artists."""
    comps = list(dict.fromkeys(r["composition"] for r in results))
    width = 0.8 / max(len(directions), 1)
    colors = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")
    artists: list[Artist] = []
    for j, d in enumerate(directions):
        vals, hatches = [], []
        for c in comps:
            r = next((r for r in results if r["composition"] == c and r["direction"] == d), None)
            vals.append(r["max_survived_n"] if r is not None else np.nan)
            hatches.append("//" if r is not None and r["censored"] else "")
        x = np.arange(len(comps)) + (j - (len(directions) - 1) / 2) * width
        bars = ax.bar(x, vals, width=width, color=colors[j % len(colors)], label=d)
        for b, h, v in zip(bars, hatches, vals, strict=True):
            b.set_hatch(h)
            if np.isfinite(v):
                ax.annotate(
                    (">=" if h else "") + f"{v:g}",
                    (b.get_x() + b.get_width() / 2, v),
                    ha="center",
                    va="bottom",
                    fontsize=7,
                )
        artists += list(bars)
    ax.set_xticks(np.arange(len(comps)), comps)
    ax.set_ylabel(f"largest surviving {pulse_s:g} s push [N]")
    ax.grid(True, axis="y", linewidth=0.3, alpha=0.5)
    return artists
