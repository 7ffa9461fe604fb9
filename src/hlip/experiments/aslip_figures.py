"""The aSLIP figures of the seed: Fig. 4(b) (the optimized stepping-in-place gait) and Fig. 5 (walking).

Every walk starts from the one optimized gait (:func:`hlip.aslip.walking.get_gait`, cached), steps in
place for 2 s, then the command ramps at 0.3 m/s^2 to v^d; the H-LIP stepping (deadbeat gain) places the
swing foot. Each maker writes ``<name>.png`` and ``<name>.csv`` (or ``.json``) into ``out_dir`` and returns
the paths; ``quick=True`` shortens the walks and thins the sweeps (for tests). Sweeps run on all cores.

* ``fig4b``: leg lengths, leg forces and mass height of the optimized gait.
* ``fig5a``: time-lapse stick figures of walks from stepping in place (P1 and P2).
* ``fig5b``: phase plots ``(x - stance foot, x_dot)`` of P1 and P2 walks over the H-LIP's orbits.
* ``fig5c``: leg forces and mass velocity vs time of a P1 and a P2 walk.
* ``fig5d``: T_SSP and step length per step of the same walks.
* ``fig5e``: P1 sweep v^d = 0.1 ... 0.9 m/s: converged T_SSP, step length and velocity error, with the
  default controller (matched H-LIP timed by each stance's realised durations, vertical push-off and
  swing), the same with the gait's durations, the actuated swing leg, and the plain one (the gait's
  H-LIP, the replayed leg length).
* ``fig5f``: Raibert-style derivative term K_d (v_i - v_{i-1}), K_d in [-0.04, 0.04] s, at 0.3 m/s.
* ``aslip_mismatch``: the P1 velocity error carried by each step-to-step mismatch term (DSP, SSP timing,
  SSP flow, period; :mod:`hlip.aslip.mismatch`) for the four combinations of the stepping model (H-LIP
  of the gait / matched) and the push-off leg output (length / vertical).
* ``aslip_leg_spring``: the identified K(L), D(L) (:mod:`hlip.robots.cassie.leg_spring`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from hlip.aslip.matching import GaitLinearization
from hlip.aslip.mismatch import step_mismatch, velocity_error_terms
from hlip.aslip.model import ASLIPParams
from hlip.aslip.sim import SimLog
from hlip.aslip.trajopt import Gait
from hlip.aslip.walking import (
    DEFAULT_RAMP,
    DEFAULT_T_COMMAND,
    DEFAULT_TIME_AFTER,
    WalkResult,
    get_gait,
    sweep,
)
from hlip.dynamics import ssp_flow
from hlip.experiments.output import save_png, write_csv
from hlip.orbits import Stance, p1_orbit, p2_orbit
from hlip.params import HLIPParams
from hlip.plotting.aslip_plots import (
    plot_error_terms,
    plot_gait_forces,
    plot_gait_height,
    plot_gait_legs,
    plot_hlip_orbit,
    plot_phase_segments,
    plot_step_series,
    plot_sweep,
    plot_time_lapse,
    plot_time_series,
)
from hlip.robots.cassie.leg_spring import cassie_aslip_params

__all__ = [
    "FIGURES",
    "P1_SWEEP",
    "P1_WALKS",
    "P2_WALKS",
    "RAIBERT_KD",
    "hlip_orbit_segments",
    "make_aslip_leg_spring",
    "make_aslip_mismatch",
    "make_fig4b",
    "make_fig5a",
    "make_fig5b",
    "make_fig5c",
    "make_fig5d",
    "make_fig5e",
    "make_fig5f",
    "ssp_segments",
]

FloatArray = NDArray[np.float64]
P1_WALKS = (0.3, 0.6, 0.9)  # [m/s]
P2_WALKS = (0.2, 0.4)  # [m/s]
P2_X_MINUS_LEFT = -0.05  # [m] (seed)
P1_SWEEP = tuple(round(0.1 * k, 1) for k in range(1, 10))  # [m/s]
RAIBERT_KD = (-0.04, -0.02, 0.0, 0.02, 0.04)  # [s]
RAIBERT_V = 0.3  # [m/s]
_COLORS = ("C0", "C1", "C2", "C3", "C4", "C5")


def _setup() -> tuple[Gait, ASLIPParams]:
    params = cassie_aslip_params()
    gait, _ = get_gait(params)
    return gait, params


def _duration(quick: bool, v: float) -> float | None:
    # the evaluation of docs/aslip.md: 10 s after the command ramp (quick: 3 s)
    return DEFAULT_T_COMMAND + abs(v) / DEFAULT_RAMP + (3.0 if quick else DEFAULT_TIME_AFTER)


def _walks(gait: Gait, params: ASLIPParams, jobs: list[dict[str, Any]]) -> list[WalkResult]:
    return sweep(gait, params, jobs, processes=os.cpu_count())


def ssp_segments(log: SimLog, stride: int = 1) -> list[tuple[FloatArray, FloatArray, int]]:
    """Contiguous SSP pieces of a log as ``(x - stance foot, x_dot, stance)``."""
    ssp = log.domain == 0
    out: list[tuple[FloatArray, FloatArray, int]] = []
    idx = np.flatnonzero(ssp)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[0], breaks + 1])
    ends = np.concatenate([breaks + 1, [idx.size]])
    for a, b in zip(starts, ends, strict=True):
        sel = idx[a:b:stride] if b - a > 2 * stride else idx[a:b]
        st = int(log.stance[sel[0]])
        foot = log.feet[st, sel]
        out.append((log.X[0, sel] - foot, log.X[2, sel], st))
    return out


def hlip_orbit_segments(
    params: HLIPParams, orbit: str, v: float, n: int = 60
) -> list[tuple[FloatArray, FloatArray]]:
    """SSP arcs of the H-LIP's P1 orbit (one) or P2 orbit (left and right) for velocity ``v``."""
    t = np.linspace(0.0, params.t_ssp, n)
    if orbit == "p1":
        b = p1_orbit(params, v).states
        x, xd = ssp_flow(params, b.x_post, b.v_post, t)
        return [(x, xd)]
    o = p2_orbit(params, v, P2_X_MINUS_LEFT)
    segs = []
    for s in (Stance.LEFT, Stance.RIGHT):
        b = o.stance(s)
        x, xd = ssp_flow(params, b.x_post, b.v_post, t)
        segs.append((x, xd))
    return segs


def _hlip(gait: Gait, params: ASLIPParams) -> HLIPParams:
    return HLIPParams(z0=gait.z0, t_ssp=gait.t_ssp, t_dsp=gait.t_dsp, g=params.g)


def _gait_series(gait: Gait) -> dict[str, FloatArray]:
    t = np.concatenate([gait.ssp.t, gait.t_ssp + gait.dsp.t[1:]])
    X = np.hstack([gait.ssp.X, gait.dsp.X[:, 1:]])
    F = np.hstack([gait.ssp.F, gait.dsp.F[:, 1:]])
    return {"t": t, "L0": X[4], "L1": X[6], "F0": F[0], "F1": F[1], "z": X[1], "x": X[0]}


def make_fig4b(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 4(b): leg length, force and mass height of the optimized stepping-in-place gait."""
    gait, params = _setup()
    d = _gait_series(gait)
    fig = Figure(figsize=(5.0, 6.0))
    axs = fig.subplots(3, 1, sharex=True)
    plot_gait_legs(axs[0], d["t"], d["L0"], d["L1"], gait.t_ssp, gait.t_dsp)
    plot_gait_forces(axs[1], d["t"], d["F0"], d["F1"], gait.t_ssp, gait.t_dsp, params.m * params.g)
    plot_gait_height(axs[2], d["t"], d["z"], gait.t_ssp, gait.t_dsp, gait.z0)
    fig.suptitle(
        f"optimized stepping in place: $T_{{SSP}}$ = {gait.t_ssp:.3f} s, $T_{{DSP}}$ = {gait.t_dsp:.3f} s, "
        f"cost {gait.cost:.1f}",
        fontsize=9,
    )
    png = save_png(fig, out_dir, "fig4b", quick)
    rows = zip(*(d[k] for k in ("t", "L0", "L1", "F0", "F1", "z", "x")), strict=True)
    csv_ = write_csv(
        out_dir, "fig4b", ["t", "L1", "L2", "F1", "F2", "z", "x"], ([float(c) for c in r] for r in rows)
    )
    return [png, csv_]


def _walk_jobs(quick: bool) -> list[dict[str, Any]]:
    p1 = P1_WALKS[::2] if quick else P1_WALKS
    p2 = P2_WALKS[:1] if quick else P2_WALKS
    jobs = [{"orbit": "p1", "velocity": v, "duration": _duration(quick, v)} for v in p1]
    jobs += [
        {"orbit": "p2", "velocity": v, "x_minus_left": P2_X_MINUS_LEFT, "duration": _duration(quick, v)}
        for v in p2
    ]
    return jobs


_WALK_CACHE: dict[bool, tuple[Gait, ASLIPParams, list[WalkResult]]] = {}


def _example_walks(quick: bool) -> tuple[Gait, ASLIPParams, list[WalkResult]]:
    hit = _WALK_CACHE.get(quick)
    if hit is None:
        gait, params = _setup()
        hit = (gait, params, _walks(gait, params, _walk_jobs(quick)))
        _WALK_CACHE[quick] = hit
    return hit


def _label(r: WalkResult) -> str:
    return f"{r.orbit.upper()} {r.velocity:.1f} m/s"


def make_fig5a(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 5(a): time-lapse of walks from stepping in place (the fastest P1 walk and a P2 walk)."""
    _, _, walks = _example_walks(quick)
    chosen = [[r for r in walks if r.orbit == "p1"][-1], [r for r in walks if r.orbit == "p2"][-1]]
    fig = Figure(figsize=(10.0, 4.6), layout="constrained")
    axs = fig.subplots(len(chosen), 1)
    rows: list[list[object]] = []
    for ax, r in zip(axs, chosen, strict=True):
        log = r.sim.log
        assert log is not None
        t_show = np.arange(1.8, min(log.t[-1], 1.8 + (3.0 if quick else 6.0)), 0.1)
        idx = np.searchsorted(log.t, t_show)
        idx = idx[idx < log.t.size]
        mass = log.X[[0, 1]][:, idx].T
        feet = log.feet[:, idx].T
        contact = np.zeros((idx.size, 2))
        for j, k in enumerate(idx):
            if log.domain[k] == 1:
                contact[j] = 1
            else:
                contact[j, log.stance[k]] = 1
        color = "C0" if r.orbit == "p1" else "C3"
        plot_time_lapse(ax, mass, feet, contact, np.full((idx.size, 2), np.nan), color=color)
        ax.set_title(
            f"{_label(r)}: stepping in place, then the command (t = {t_show[0]:.1f} to "
            f"{t_show[-1]:.1f} s, every 0.1 s; stance legs only)",
            fontsize=8,
        )
        for j, k in enumerate(idx):
            rows.append(
                [
                    r.orbit,
                    r.velocity,
                    float(log.t[k]),
                    float(mass[j, 0]),
                    float(mass[j, 1]),
                    float(feet[j, 0]),
                    float(feet[j, 1]),
                    int(contact[j, 0]),
                    int(contact[j, 1]),
                ]
            )
    png = save_png(fig, out_dir, "fig5a", quick)
    csv_ = write_csv(out_dir, "fig5a", ["orbit", "v_d", "t", "x", "z", "foot0", "foot1", "c0", "c1"], rows)
    return [png, csv_]


def make_fig5b(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 5(b): phase plots of P1 and P2 walks over the H-LIP's orbits (black)."""
    gait, params, walks = _example_walks(quick)
    H = _hlip(gait, params)
    fig = Figure(figsize=(8.5, 3.6))
    axs = fig.subplots(1, 2)
    rows: list[list[object]] = []
    for ax, orbit in zip(axs, ("p1", "p2"), strict=True):
        mine = [r for r in walks if r.orbit == orbit]
        for i, r in enumerate(mine):
            assert r.sim.log is not None
            segs = ssp_segments(r.sim.log, stride=5)
            plot_phase_segments(ax, [(x, v) for x, v, _ in segs], _COLORS[i], _label(r))
            for k, (x, v, st) in enumerate(segs):
                rows += [
                    [orbit, r.velocity, "aslip", k, st, float(a), float(b)] for a, b in zip(x, v, strict=True)
                ]
            for k, (x, v) in enumerate(hlip_orbit_segments(H, orbit, r.velocity)):
                plot_hlip_orbit(ax, [(x, v)], "H-LIP orbit" if i == 0 and k == 0 else None)
                rows += [
                    [orbit, r.velocity, "hlip", k, k, float(a), float(b)] for a, b in zip(x, v, strict=True)
                ]
        ax.set_xlabel("$x$ - stance foot [m]")
        ax.set_ylabel(r"$\dot{x}$ [m/s]")
        ax.set_title(
            f"{orbit.upper()} stepping" + (f", $x^-_L$ = {P2_X_MINUS_LEFT} m" if orbit == "p2" else ""),
            fontsize=9,
        )
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(fontsize=7, loc="upper left")
    png = save_png(fig, out_dir, "fig5b", quick)
    csv_ = write_csv(out_dir, "fig5b", ["orbit", "v_d", "source", "segment", "stance", "x", "xdot"], rows)
    return [png, csv_]


def _pair(walks: list[WalkResult]) -> list[WalkResult]:
    p1 = [r for r in walks if r.orbit == "p1"]
    p2 = [r for r in walks if r.orbit == "p2"]
    return [p1[len(p1) // 2], p2[-1]]


def make_fig5c(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 5(c): leg forces and mass velocity vs time of a P1 (red) and a P2 (blue) walk."""
    _, _, walks = _example_walks(quick)
    fig = Figure(figsize=(7.0, 5.0))
    axs = fig.subplots(3, 1, sharex=True)
    rows: list[list[object]] = []
    for r, color in zip(_pair(walks), ("C3", "C0"), strict=True):
        log = r.sim.log
        assert log is not None
        s = slice(None, None, 2)
        plot_time_series(
            axs[0], log.t[s], log.F[0, s], color=color, label=_label(r), ylabel="$F_L$ [N]", lw=0.7
        )
        plot_time_series(axs[1], log.t[s], log.F[1, s], color=color, ylabel="$F_R$ [N]", lw=0.7)
        plot_time_series(axs[2], log.t[s], log.X[2, s], color=color, ylabel=r"$\dot{x}$ [m/s]", lw=0.8)
        cmd = np.clip((log.t - 2.0) * 0.3, 0.0, r.velocity)
        plot_time_series(axs[2], log.t, cmd, color=color, ls=":", lw=0.8)
        rows += [
            [r.orbit, r.velocity, float(log.t[k]), float(log.F[0, k]), float(log.F[1, k]), float(log.X[2, k])]
            for k in range(0, log.t.size, 5)
        ]
    axs[0].legend(fontsize=7, loc="upper right")
    axs[2].set_xlabel("time [s] (dotted: command)")
    png = save_png(fig, out_dir, "fig5c", quick)
    csv_ = write_csv(out_dir, "fig5c", ["orbit", "v_d", "t", "F_left", "F_right", "xdot"], rows)
    return [png, csv_]


def make_fig5d(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 5(d): T_SSP and step length per step of the same two walks."""
    _, _, walks = _example_walks(quick)
    fig = Figure(figsize=(6.0, 4.0))
    axs = fig.subplots(2, 1, sharex=True)
    rows: list[list[object]] = []
    for r, color in zip(_pair(walks), ("C3", "C0"), strict=True):
        k = [s.index for s in r.sim.steps]
        plot_step_series(
            axs[0], k, [s.t_ssp for s in r.sim.steps], color=color, label=_label(r), ylabel="$T_{SSP}$ [s]"
        )
        plot_step_series(
            axs[1], k, [s.step_length for s in r.sim.steps], color=color, ylabel="step length $l$ [m]"
        )
        rows += [
            [r.orbit, r.velocity, s.index, s.t, s.t_ssp, s.t_dsp, s.step_length, s.velocity]
            for s in r.sim.steps
        ]
    axs[0].legend(fontsize=7)
    axs[1].set_xlabel("step")
    png = save_png(fig, out_dir, "fig5d", quick)
    csv_ = write_csv(
        out_dir, "fig5d", ["orbit", "v_d", "step", "t", "t_ssp", "t_dsp", "step_length", "velocity"], rows
    )
    return [png, csv_]


def make_fig5e(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 5(e): P1 walks at v^d = 0.1 ... 0.9 m/s: converged T_SSP, step length, velocity error."""
    gait, params = _setup()
    vs = P1_SWEEP[::4] if quick else P1_SWEEP
    variants = FIG5E_VARIANTS
    jobs = [
        {
            "orbit": "p1",
            "velocity": v,
            "hlip": hl,
            "pushoff": po,
            "swing": sw,
            "timing": tm,
            "indexing": ix,
            "flow": fl,
            "record": False,
            "duration": _duration(False, v),
        }
        for hl, po, sw, tm, ix, fl in variants
        for v in vs
    ]
    res_all = _walks(gait, params, jobs)
    fig = Figure(figsize=(5.0, 6.4))
    axs = fig.subplots(3, 1, sharex=True)
    rows: list[list[object]] = []
    for i, (hl, po, sw, tm, ix, fl) in enumerate(variants):
        key = (hl, po, sw, tm, ix, fl)
        res = [r for r in res_all if (r.hlip, r.pushoff, r.swing, r.timing, r.indexing, r.flow) == key]
        v = np.array([r.velocity for r in res])
        if hl == "matched":
            label = f"{ix} indexing, {fl} flow" + (" (default)" if i == 0 else "")
        else:
            label = f"plain (H-LIP {hl}, push-off {po}, swing {sw})"
        c = _COLORS[i]
        plot_sweep(axs[0], v, [r.summary.t_ssp for r in res], ylabel="converged $T_{SSP}$ [s]", color=c)
        plot_sweep(axs[1], v, [r.summary.step_length for r in res], ylabel="converged $l$ [m]", color=c)
        plot_sweep(
            axs[2],
            v,
            [100 * r.summary.velocity_error for r in res],
            ylabel="velocity error [%]",
            band=(-2, 2) if i == 0 else None,
            color=c,
            label=label,
        )
        rows += [
            [
                hl,
                po,
                sw,
                tm,
                ix,
                fl,
                r.velocity,
                r.sim.fell,
                r.summary.velocity,
                r.summary.velocity_error,
                r.summary.t_ssp,
                r.summary.t_dsp,
                r.summary.step_length,
            ]
            for r in res
        ]
    axs[2].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=1)
    axs[2].set_xlabel("$v^d$ [m/s]")
    axs[0].set_title(
        "P1, 10 s after the ramp, last 3 steps (band: $\\pm$2 %); matched H-LIP, realised timing", fontsize=8
    )
    png = save_png(fig, out_dir, "fig5e", quick)
    header = [
        "hlip",
        "pushoff",
        "swing",
        "timing",
        "indexing",
        "flow",
        "v_d",
        "fell",
        "velocity",
        "velocity_error",
        "t_ssp",
        "t_dsp",
        "step_length",
    ]
    csv_ = write_csv(out_dir, "fig5e", header, rows)
    return [png, csv_]


# fig5e (hlip, pushoff, swing, timing, indexing, flow; timing and flow act with the matched H-LIP only):
# the default (touchdown indexing, the law on each stance's realised durations and realised flow), the
# same with the gait's flow (the indexing alone), the previous default (step indexing, the gait's flow),
# the plain controller
FIG5E_VARIANTS = (
    ("matched", "vertical", "vertical", "realised", "touchdown", "realised"),
    ("matched", "vertical", "vertical", "realised", "touchdown", "gait"),
    ("matched", "vertical", "vertical", "realised", "step", "gait"),
    ("gait", "length", "length", "gait", "step", "gait"),
)
# the mismatch analysis was measured with the actuated swing leg (``swing="length"``) and the gait-timed
# law (``timing="gait"``: the models below are the gait-timed maps), docs/aslip.md
MISMATCH_VARIANTS = (("gait", "length"), ("matched", "length"), ("gait", "vertical"), ("matched", "vertical"))


def make_aslip_mismatch(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """P1 velocity error carried by each step-to-step mismatch term (:mod:`hlip.aslip.mismatch`), per
    speed, for the stepping model (gait's H-LIP / matched) x push-off output (length / vertical)."""
    gait, params = _setup()
    vs = P1_SWEEP[::4] if quick else P1_SWEEP
    models = {
        "gait": GaitLinearization.hlip(gait.z0, gait.t_ssp, gait.t_dsp, params.g),
        "matched": GaitLinearization.from_gait(gait),
    }
    jobs = [
        {
            "orbit": "p1",
            "velocity": v,
            "hlip": hl,
            "pushoff": po,
            "swing": "length",
            "timing": "gait",
            "indexing": "step",
            "flow": "gait",
            "duration": _duration(quick, v),
        }
        for hl, po in MISMATCH_VARIANTS
        for v in vs
    ]
    res = _walks(gait, params, jobs)
    fig = Figure(figsize=(9.0, 6.4))
    axs = fig.subplots(2, 2, sharex=True, sharey=True).ravel()
    rows: list[list[object]] = []
    names = ("dsp", "timing", "ssp", "period")
    for ax, (hl, po) in zip(axs, MISMATCH_VARIANTS, strict=True):
        mine = [r for r in res if r.hlip == hl and r.pushoff == po and not r.sim.fell]
        terms: dict[str, list[float]] = {n: [] for n in names}
        meas = []
        for r in mine:
            mm = step_mismatch(r.sim, models[hl])
            te = velocity_error_terms(mm, models[hl], r.velocity)
            for n in names:
                terms[n].append(100 * te[n])
            meas.append(100 * r.summary.velocity_error)
            w = mm.total
            errs = [te[n] for n in (*names, "predicted")]
            rows.append([hl, po, r.velocity, r.summary.velocity_error, *errs, w[0], w[1], mm.t_ssp, mm.t_dsp])
        labels = {"dsp": "DSP flow", "timing": "SSP timing", "ssp": "SSP flow", "period": "period"}
        plot_error_terms(
            ax,
            [r.velocity for r in mine],
            {labels[n]: terms[n] for n in names},
            meas,
            title=f"stepping model: {'H-LIP of the gait' if hl == 'gait' else 'matched'}; push-off: {po}",
        )
    axs[0].legend(fontsize=7)
    png = save_png(fig, out_dir, "aslip_mismatch", quick)
    header = ["hlip", "pushoff", "v_d", "velocity_error", *(f"err_{n}" for n in names), "err_predicted"]
    header += ["w_x", "w_v", "t_ssp", "t_dsp"]
    csv_ = write_csv(out_dir, "aslip_mismatch", header, rows)
    return [png, csv_]


def make_fig5f(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 5(f): H-LIP stepping plus K_d (v_i - v_{i-1}), K_d in [-0.04, 0.04] s, at 0.3 m/s."""
    gait, params = _setup()
    kds = RAIBERT_KD[::2] if quick else RAIBERT_KD
    res = _walks(
        gait,
        params,
        [
            {
                "orbit": "p1",
                "velocity": RAIBERT_V,
                "raibert_kd": kd,
                "record": False,
                "duration": _duration(quick, RAIBERT_V),
            }
            for kd in kds
        ],
    )
    fig = Figure(figsize=(6.0, 3.4))
    ax = fig.subplots()
    rows: list[list[object]] = []
    for i, r in enumerate(res):
        steps = [s for s in r.sim.steps if s.t >= 1.5]
        plot_step_series(
            ax,
            [s.index for s in steps],
            [s.step_length for s in steps],
            color=_COLORS[i],
            label=f"$K_d$ = {r.raibert_kd:+.2f} s" + (" (fell)" if r.sim.fell else ""),
            ylabel="step length $l$ [m]",
        )
        rows += [[r.raibert_kd, s.index, s.t, s.step_length, s.velocity] for s in r.sim.steps]
    K = GaitLinearization.from_gait(gait).deadbeat_gain()
    ax.set_title(
        f"P1 at {RAIBERT_V} m/s, matched deadbeat K = ({K[0]:.3f}, {K[1]:.3f} s)"
        " plus $K_d (v_i - v_{i-1})$",
        fontsize=8,
    )
    ax.set_xlabel("step")
    ax.legend(fontsize=7)
    png = save_png(fig, out_dir, "fig5f", quick)
    csv_ = write_csv(out_dir, "fig5f", ["K_d", "step", "t", "step_length", "velocity"], rows)
    return [png, csv_]


def make_aslip_leg_spring(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """The identified leg spring K(L), D(L) used by the aSLIP (needs the Cassie model)."""
    from hlip.plotting.leg_spring_plots import plot_leg_spring
    from hlip.robots.cassie.leg_spring import identify_leg_spring

    fit = identify_leg_spring()
    fig = Figure(figsize=(8.0, 3.2))
    ax_k, ax_d = fig.subplots(1, 2)
    plot_leg_spring(fit, ax_k, ax_d)
    png = save_png(fig, out_dir, "aslip_leg_spring", quick)
    data = {
        "L": fit.L.tolist(),
        "K": fit.K.tolist(),
        "D": fit.D.tolist(),
        "D_model": fit.D_model.tolist(),
        "mass": fit.mass,
        "damping_ratio": fit.damping_ratio,
    }
    js = out_dir / "aslip_leg_spring.json"
    js.write_text(json.dumps(data, indent=1))
    return [png, js]


FIGURES: dict[str, Callable[..., list[Path]]] = {
    "aslip_leg_spring": make_aslip_leg_spring,
    "aslip_mismatch": make_aslip_mismatch,
    "fig4b": make_fig4b,
    "fig5a": make_fig5a,
    "fig5b": make_fig5b,
    "fig5c": make_fig5c,
    "fig5d": make_fig5d,
    "fig5e": make_fig5e,
    "fig5f": make_fig5f,
}
