"""The H-LIP figures of the seed: Fig. 2(b)-(d) (orbits) and Fig. 3(a)-(d) (stepping stabilization).

Each maker writes ``<name>.png`` and ``<name>.csv`` (the plotted data, long format) into ``out_dir``
and returns both paths. ``quick=True`` uses fewer samples and a lower resolution (for tests). The model
is :class:`~hlip.params.HLIPParams` with its defaults (z0 = 0.8 m, T_SSP = 0.35 s, T_DSP = 0.05 s,
g = 9.81 m/s^2), listed in :data:`FIGURE_PARAMS`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from hlip.domain import Domain
from hlip.dynamics import ssp_flow
from hlip.experiments.output import save_png, write_csv
from hlip.orbits import Stance, p1_orbit, p2_orbit
from hlip.params import HLIPParams
from hlip.plotting.hlip_plots import (
    energy_legend_handles,
    plot_energy_regions,
    plot_hybrid_orbit,
    plot_markers,
    plot_orbital_lines,
    plot_phase_curves,
    plot_pre_impact_series,
    style_phase_axes,
)
from hlip.simulation import HLIPTrajectory, rollout, simulate
from hlip.stepping import P1Stepping, P2Stepping, SteppingController

__all__ = [
    "FIG3_SEEDS",
    "FIGURES",
    "FIGURE_PARAMS",
    "P1_VELOCITIES",
    "P2_FAMILIES",
    "hybrid_segments",
    "make_fig2b",
    "make_fig2c",
    "make_fig2d",
    "make_fig3a",
    "make_fig3b",
    "make_fig3c",
    "make_fig3d",
    "orbit_segments",
]

FloatArray = NDArray[np.float64]
Segment = tuple[FloatArray, FloatArray]

FIGURE_PARAMS = HLIPParams()
P1_VELOCITIES = (0.2, 0.4, 0.6, 0.8)  # [m/s], Fig. 2(c)
# Fig. 2(d): (v_d [m/s], left pre-impact positions [m]) per family.
P2_FAMILIES: tuple[tuple[float, tuple[float, ...]], ...] = ((0.0, (0.04, 0.08, 0.12)), (0.4, (0.0, 0.04)))
# rng seeds of the three random initial states of Fig. 3(a)(b); picked among 2019..2029 so that the
# three draws are spread over the plane (the convergence holds from any state, see the tests).
FIG3_SEEDS = {"fig3a": 2024, "fig3b": 2021}
FIG3_P1 = 0.5  # target P1 velocity [m/s]
FIG3_P2 = (0.3, 0.02)  # target P2 velocity [m/s] and left pre-impact position [m]
FIG3_INITIAL = (0.02, 0.15)  # common initial pre-impact state of Fig. 3(c)(d) [m], [m/s]
FIG3_GAIN_FACTORS = (0.25, 0.5, 1.0, 1.5, 1.9, 2.1)  # K / K*; 2.1 is outside (0, 2 K*)
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")


def _outside_legend(ax: Axes, handles: Sequence[Artist]) -> None:
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False)


def _segment_rows(series: str, kind: str, segments: Sequence[Segment]) -> list[list[object]]:
    rows: list[list[object]] = []
    for i, (x, v) in enumerate(segments):
        rows += [[series, kind, i, float(a), float(b)] for a, b in zip(x, v, strict=True)]
    return rows


PHASE_HEADER = ("series", "kind", "segment", "x_m", "xdot_mps")


def hybrid_segments(traj: HLIPTrajectory) -> tuple[list[Segment], list[Segment]]:
    """Split a simulated trajectory into SSP arcs and the jumps between consecutive SSPs.

    A jump joins the pre-impact state of step k to the post-impact state of step k + 1 (after the DSP,
    seed Eq. 4, and the support switch, Eq. 2); the DSP itself is not drawn (seed Fig. 2 caption).
    """
    step = np.cumsum(np.r_[0, np.diff(traj.stance) != 0])
    arcs: list[Segment] = []
    for k in range(int(step[-1]) + 1):
        m = (step == k) & (traj.domain == Domain.SSP)
        if m.any():
            arcs.append((traj.x[m], traj.v[m]))
    jumps: list[Segment] = [
        (np.array([a[0][-1], b[0][0]]), np.array([a[1][-1], b[1][0]])) for a, b in itertools.pairwise(arcs)
    ]
    return arcs, jumps


def orbit_segments(
    params: HLIPParams, posts: Sequence[tuple[float, float]], n: int
) -> tuple[list[Segment], list[Segment]]:
    """SSP arcs from each post-impact state in ``posts`` (one per stance, cyclic) and the jumps from
    each arc's end to the next arc's start (closing the cycle), ``n`` samples per arc."""
    tau = np.linspace(0.0, params.t_ssp, n)
    arcs = [ssp_flow(params, x, v, tau) for x, v in posts]
    jumps: list[Segment] = []
    for i, (x, v) in enumerate(arcs):
        nx, nv = arcs[(i + 1) % len(arcs)]
        jumps.append((np.array([x[-1], nx[0]]), np.array([v[-1], nv[0]])))
    return arcs, jumps


def make_fig2b(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 2(b): SSP phase portrait with the asymptotes ``xdot = +-lam x`` and E > 0 / E < 0."""
    p = FIGURE_PARAMS
    lam = p.lam
    xlim, vlim = (-0.3, 0.3), (-1.0, 1.0)
    n = 60 if quick else 240
    curves: list[Segment] = []
    # SSP trajectories (Eq. 3) through (0, +-v0) (E = v0^2 > 0) and (+-x0, 0) (E = -lam^2 x0^2 < 0),
    # for times t in [-t_max, t_max]: each is a level set of the conserved energy E (Eq. 5), traversed
    # in the direction of time.
    t = np.linspace(-2.5 / lam, 2.5 / lam, n)
    for e in np.linspace(0.15, 0.85, 5 if quick else 7):
        for sgn in (1.0, -1.0):
            curves.append(ssp_flow(p, 0.0, sgn * e, t))
            curves.append(ssp_flow(p, sgn * 0.3 * e, 0.0, t))
    fig = Figure(figsize=(7.2, 4.2))
    ax = fig.add_subplot()
    plot_energy_regions(ax, lam, xlim, vlim)
    plot_phase_curves(ax, curves, color="0.4", linewidth=0.7, label="SSP flow (level sets of $E$)")
    # Direction of the flow: arrows at the samples where the curve crosses the middle of its time span.
    for x, v in curves:
        i = len(x) // 2 + len(x) // 8
        ax.annotate(
            "",
            xy=(x[i + 1], v[i + 1]),
            xytext=(x[i], v[i]),
            arrowprops={"arrowstyle": "->", "color": "0.4", "lw": 0.8},
        )
    ax.set_xlim(*xlim)
    ax.set_ylim(*vlim)
    style_phase_axes(ax, title=rf"(b) SSP phase portrait, $\lambda$ = {lam:.3f} 1/s")
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + energy_legend_handles(), loc="lower right", fontsize=8)
    png = save_png(fig, out_dir, "fig2b", quick)
    data = write_csv(out_dir, "fig2b", PHASE_HEADER, _segment_rows("ssp_flow", "ssp", curves))
    return [png, data]


def make_fig2c(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 2(c): P1 orbits of several velocities on the orbital lines ``xdot = +-sigma1 x``."""
    p = FIGURE_PARAMS
    n = 30 if quick else 120
    xlim = (-0.2, 0.2)
    fig = Figure(figsize=(7.2, 4.2))
    ax = fig.add_subplot()
    vmax = 1.1 * max(P1_VELOCITIES) * p.period / (2.0 / p.sigma1 + p.t_dsp) * 1.15
    plot_energy_regions(ax, p.lam, xlim, (-0.15, vmax))
    plot_orbital_lines(
        ax,
        p.sigma1,
        0.0,
        xlim,
        label=rf"orbital lines $\dot{{x}}=\pm\sigma_1 x$, $\sigma_1$={p.sigma1:.2f} 1/s",
    )
    rows: list[list[object]] = []
    for i, vd in enumerate(P1_VELOCITIES):
        b = p1_orbit(p, vd).states
        arcs, jumps = orbit_segments(p, [(b.x_post, b.v_post)], n)
        plot_hybrid_orbit(ax, arcs, jumps, color=COLORS[i], label=rf"P1, $v^d$ = {vd:g} m/s")
        plot_markers(ax, [b.x_pre], [b.v_pre], color=COLORS[i], size=16)
        rows += _segment_rows(f"vd={vd:g}", "ssp", arcs) + _segment_rows(f"vd={vd:g}", "jump", jumps)
    style_phase_axes(ax, title="(c) P1 orbits (SSP solid, support switch dashed)")
    handles, _ = ax.get_legend_handles_labels()
    _outside_legend(ax, handles + energy_legend_handles())
    png = save_png(fig, out_dir, "fig2c", quick)
    return [png, write_csv(out_dir, "fig2c", PHASE_HEADER, rows)]


def make_fig2d(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 2(d): P2 orbits on the orbital lines ``xdot = +-sigma2 x + d2`` (Eq. 12 corrected)."""
    p = FIGURE_PARAMS
    n = 30 if quick else 120
    xlim = (-0.2, 0.2)
    fig = Figure(figsize=(7.2, 4.2))
    ax = fig.add_subplot()
    plot_energy_regions(ax, p.lam, xlim, (-0.5, 0.8))
    rows: list[list[object]] = []
    c = 0
    for j, (vd, xls) in enumerate(P2_FAMILIES):
        d2 = p2_orbit(p, vd, 0.0).d2
        plot_orbital_lines(
            ax,
            p.sigma2,
            d2,
            xlim,
            color="0.2",
            linestyle=":" if j == 0 else "-.",
            label=rf"$\dot{{x}}=\pm\sigma_2 x + d_2$, $v^d$={vd:g} m/s, $d_2$={d2:.3f} m/s",
        )
        for xl in xls:
            o = p2_orbit(p, vd, xl)
            posts = [(o.left.x_post, o.left.v_post), (o.right.x_post, o.right.v_post)]
            arcs, jumps = orbit_segments(p, posts, n)
            name = f"vd={vd:g},xL={xl:g}"
            plot_hybrid_orbit(ax, arcs, jumps, color=COLORS[c], label=rf"P2, $v^d$={vd:g}, $x^-_L$={xl:g} m")
            plot_markers(ax, [o.left.x_pre], [o.left.v_pre], color=COLORS[c], marker="o", size=16)
            plot_markers(ax, [o.right.x_pre], [o.right.v_pre], color=COLORS[c], marker="s", size=16)
            rows += _segment_rows(name, "ssp", arcs) + _segment_rows(name, "jump", jumps)
            c += 1
    style_phase_axes(
        ax, title=rf"(d) P2 orbits, $\sigma_2$ = {p.sigma2:.2f} 1/s (pre-impact: o left, s right)"
    )
    handles, _ = ax.get_legend_handles_labels()
    _outside_legend(ax, handles + energy_legend_handles())
    png = save_png(fig, out_dir, "fig2d", quick)
    return [png, write_csv(out_dir, "fig2d", PHASE_HEADER, rows)]


def _random_initial_states(rng: np.random.Generator, count: int) -> list[tuple[float, float]]:
    """SSP initial states drawn uniformly in x in [-0.2, 0.1] m, xdot in [-0.2, 1.0] m/s."""
    return [(float(rng.uniform(-0.2, 0.1)), float(rng.uniform(-0.2, 1.0))) for _ in range(count)]


def _stabilization_phase(
    out_dir: Path, name: str, title: str, ctrl: SteppingController, quick: bool, n_steps: int
) -> list[Path]:
    p = ctrl.params
    rng = np.random.default_rng(FIG3_SEEDS[name])
    inits = _random_initial_states(rng, 3)
    fig = Figure(figsize=(7.2, 4.2))
    ax = fig.add_subplot()
    rows: list[list[object]] = []
    dt = 0.01 if quick else 0.0025
    for i, (x0, v0) in enumerate(inits):
        traj = simulate(p, x0, v0, ctrl, n_steps, dt=dt)
        arcs, jumps = hybrid_segments(traj)
        plot_hybrid_orbit(
            ax,
            arcs,
            jumps,
            color=COLORS[i + 1],
            linewidth=1.0,
            alpha=0.85,
            label=f"from ({x0:+.3f} m, {v0:+.3f} m/s)",
        )
        plot_markers(ax, [x0], [v0], color=COLORS[i + 1], marker="D", size=24)
        rows += _segment_rows(f"init{i}", "ssp", arcs) + _segment_rows(f"init{i}", "jump", jumps)
    o = ctrl.orbit
    posts = [
        (o.stance(s).x_post, o.stance(s).v_post)
        for s in ((Stance.LEFT,) if o.kind == "p1" else (Stance.LEFT, Stance.RIGHT))
    ]
    arcs, jumps = orbit_segments(p, posts, 100)
    plot_hybrid_orbit(ax, arcs, jumps, color="k", linewidth=2.4, label="desired orbit")
    rows += _segment_rows("target", "ssp", arcs) + _segment_rows("target", "jump", jumps)
    xlim, vlim = ax.get_xlim(), ax.get_ylim()
    if o.kind == "p1":
        plot_orbital_lines(ax, p.sigma1, 0.0, xlim, label=r"$\dot{x}=\pm\sigma_1 x$")
    else:
        plot_orbital_lines(ax, p.sigma2, o.d2, xlim, label=r"$\dot{x}=\pm\sigma_2 x+d_2$")
    ax.set_xlim(*xlim)
    ax.set_ylim(*vlim)
    style_phase_axes(ax, title=title)
    _outside_legend(ax, ax.get_legend_handles_labels()[0])
    png = save_png(fig, out_dir, name, quick)
    return [png, write_csv(out_dir, name, PHASE_HEADER, rows)]


def make_fig3a(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 3(a): deadbeat stepping (Eq. 13 with K*, Eq. 15) to a P1 orbit from 3 random states."""
    ctrl = P1Stepping(FIGURE_PARAMS, FIG3_P1, "deadbeat")
    title = f"(a) stabilization to P1 ($v^d$ = {FIG3_P1:g} m/s), $K=K^*$"
    return _stabilization_phase(out_dir, "fig3a", title, ctrl, quick, 5 if quick else 7)


def make_fig3b(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 3(b): deadbeat stepping (Eq. 19 with K*) to a P2 orbit from 3 random states."""
    vd, xl = FIG3_P2
    ctrl = P2Stepping(FIGURE_PARAMS, vd, xl, "deadbeat")
    title = f"(b) stabilization to P2 ($v^d$ = {vd:g} m/s, $x^-_L$ = {xl:g} m), $K=K^*$"
    return _stabilization_phase(out_dir, "fig3b", title, ctrl, quick, 6 if quick else 8)


def _gain_study(
    out_dir: Path, name: str, title: str, make: Callable[[float], SteppingController], quick: bool
) -> list[Path]:
    p = FIGURE_PARAMS
    n_steps = 8 if quick else 12
    x0, v0 = FIG3_INITIAL
    fig = Figure(figsize=(7.4, 5.0))
    ax_x, ax_v = fig.subplots(2, 1, sharex=True)
    rows: list[list[object]] = []
    target = None
    lims = [np.inf, -np.inf, np.inf, -np.inf]  # y-limits from the stabilizing gains only
    for i, f in enumerate(FIG3_GAIN_FACTORS):
        K = f * p.deadbeat_gain
        ctrl = make(K)
        r = rollout(p, x0, v0, ctrl, n_steps)
        inside = 0.0 < K < p.gain_range[1]
        label = rf"$K$ = {f:g}$K^*$" + ("" if inside else r" (outside $(0, 2K^*)$)")
        plot_pre_impact_series(
            ax_x,
            ax_v,
            np.arange(n_steps + 1),
            r.x,
            r.v,
            label=label,
            color=COLORS[i],
            linestyle="-" if inside else "--",
            marker="o" if inside else "x",
        )
        rows += [
            [f, K, k, float(r.x[k]), float(r.v[k]), float(r.step_length[k]), int(r.stance[k])]
            for k in range(n_steps + 1)
        ]
        target = ctrl
        if inside:
            lims = [
                min(lims[0], r.x.min()),
                max(lims[1], r.x.max()),
                min(lims[2], r.v.min()),
                max(lims[3], r.v.max()),
            ]
    assert target is not None
    stances = (Stance.LEFT,) if target.orbit.kind == "p1" else (Stance.LEFT, Stance.RIGHT)
    for s_ in stances:
        tx, tv = target.desired_pre_impact(s_)
        tag = "" if len(stances) == 1 else f" ({s_.name.lower()} stance)"
        style = "-" if s_ is Stance.LEFT else "-."
        ax_x.axhline(tx, color="k", linestyle=style, linewidth=1.8, alpha=0.4, zorder=0, label=f"orbit{tag}")
        ax_v.axhline(tv, color="k", linestyle=style, linewidth=1.8, alpha=0.4, zorder=0, label=f"orbit{tag}")
    for ax, lo, hi in ((ax_x, lims[0], lims[1]), (ax_v, lims[2], lims[3])):
        pad = 0.12 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
    ax_x.set_title(title + rf", $K^*$ = {p.deadbeat_gain:.4f} s")
    _outside_legend(ax_x, ax_x.get_legend_handles_labels()[0])
    png = save_png(fig, out_dir, name, quick)
    header = ("gain_factor", "gain_s", "step", "x_pre_m", "v_pre_mps", "step_length_m", "stance")
    return [png, write_csv(out_dir, name, header, rows)]


def make_fig3c(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 3(c): effect of the gain K (Eq. 13) on x^- and xdot^- for the P1 orbit."""
    return _gain_study(
        out_dir,
        "fig3c",
        f"(c) gain $K$, P1 ($v^d$ = {FIG3_P1:g} m/s)",
        lambda K: P1Stepping(FIGURE_PARAMS, FIG3_P1, K),
        quick,
    )


def make_fig3d(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 3(d): effect of the gain K (Eq. 19) on x^- and xdot^- for the P2 orbit."""
    vd, xl = FIG3_P2
    return _gain_study(
        out_dir,
        "fig3d",
        f"(d) gain $K$, P2 ($v^d$ = {vd:g} m/s)",
        lambda K: P2Stepping(FIGURE_PARAMS, vd, xl, K),
        quick,
    )


FIGURES: dict[str, Callable[..., list[Path]]] = {
    "fig2b": make_fig2b,
    "fig2c": make_fig2c,
    "fig2d": make_fig2d,
    "fig3a": make_fig3a,
    "fig3b": make_fig3b,
    "fig3c": make_fig3c,
    "fig3d": make_fig3d,
}
