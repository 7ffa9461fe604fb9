"""The Cassie walking figure of the seed: Fig. 6 (a)-(e) (``fig6``) and the time-lapse (``fig6f``).

Four gaits start from stepping in place and are commanded a velocity at ``command_time`` (3.5 s, as
in the seed), each simulated for 10 s with :func:`hlip.sim.walk.run_walk`:

1. sP1-cP2 to (vx, vy) = (0.2, 0) m/s (the seed's composition);
2. sP2-cP1 to (0, 0.2) m/s (the seed's composition);
3. to (-0.25, -0.25) m/s and 4. to (0.25, -0.15) m/s: the seed does not name their compositions.
   They are chosen (:data:`GAITS`: sP2-cP2 and sP1-cP1, as in docs/cassie.md) so that the figure
   shows all four compositions (:data:`GAIT_NOTES`). Whether a run fell is in ``fig6_config.json``
   and in the panel titles ("FELL"): no result is assumed.

The four runs go through a process pool of 2 workers; each :class:`~hlip.sim.walk.WalkLog` is
cached under ``out_dir/logs/<gait>.npz`` (+ ``.json``) and reused while its config is unchanged, so
re-plotting (and ``fig6f``, which renders from the same logs) costs no simulation; the cache is keyed
on the config tree's hash and the package version (:func:`hlip.experiments.cassie_runs.run_key`).

Panels per gait (one column each): (a) sagittal (x, xdot) and coronal (y, ydot) phase plots of the COM
relative to the stance foot with the H-LIP orbit of the commanded velocity in black; (b) COM vx, vy
vs time with the command; (c) COM x, y vs time; (d) T_SSP (red) and T_DSP (blue) per step; (e) step
length and step width per step with the H-LIP orbit's targets.

The H-LIP state is the controller's (:mod:`hlip.robots.cassie.controller`): sagittal x is the COM minus the
stance foot's ankle (foot joint) in x, coronal y the COM minus the stance foot centre in y. For cP1
the controller's orbit lives about a virtual stance point offset by ``cp1_virtual_offset_m`` (see
:mod:`hlip.planner.step_planner`); the black orbit is shifted by that offset so that both curves are drawn
relative to the real stance foot. The DSP keeps the previous stance foot as reference until the
support switch, as the H-LIP does.

``quick=True`` (tests): gait 1 only, 3 s with the command at 1.5 s, lower resolution.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from hlip.config import to_dict
from hlip.domain import Domain
from hlip.dynamics import ssp_flow
from hlip.experiments.cassie_runs import run_key, run_logs, walk_ended_early
from hlip.experiments.output import save_png, write_csv
from hlip.orbits import Orbit, Stance
from hlip.planner import GaitParams, StepPlanner
from hlip.plotting.cassie_plots import (
    plot_domain_durations,
    plot_orbit,
    plot_phase_segments,
    plot_positions,
    plot_step_sizes,
    plot_velocities,
    style_cassie_phase_axes,
)
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.command import chiral_gait, command_start_s, first_stance_of, ramped_command
from hlip.robots.cassie.model import load_model
from hlip.sim.walk import WalkConfig, WalkLog

__all__ = [
    "FIGURES",
    "GAITS",
    "GAIT_NOTES",
    "GaitData",
    "GaitSpec",
    "command_function",
    "gait_configs",
    "gait_data",
    "make_fig6",
    "make_fig6f",
    "orbit_pieces",
    "plot_walk",
    "stance_relative_states",
    "timelapse_camera",
    "timelapse_times",
    "video_walk",
]

FloatArray = NDArray[np.float64]
Segment = tuple[FloatArray, FloatArray]

COLORS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2")


@dataclass(frozen=True)
class GaitSpec:
    """One gait of Fig. 6: label, orbit kind per plane and commanded velocity (vx, vy) [m/s]."""

    name: str
    sagittal: str
    coronal: str
    velocity: tuple[float, float]

    @property
    def composition(self) -> str:
        return f"s{self.sagittal.upper()}-c{self.coronal.upper()}"


GAITS: tuple[GaitSpec, ...] = (
    GaitSpec("gait1", "p1", "p2", (0.2, 0.0)),
    GaitSpec("gait2", "p2", "p1", (0.0, 0.2)),
    GaitSpec("gait3", "p2", "p2", (-0.25, -0.25)),
    GaitSpec("gait4", "p1", "p1", (0.25, -0.15)),
)
GAIT_NOTES = {
    "gait1": "seed composition sP1-cP2",
    "gait2": "seed composition sP2-cP1",
    "gait3": (
        "seed does not name it; sP2-cP2 (with sP1-cP1 for gait 4 the figure shows all four "
        "compositions); docs/cassie.md: to (-0.25, -0.25) the other three compositions fall"
    ),
    "gait4": "seed does not name it; sP1-cP1 (the fourth composition)",
}
DURATION_S = 10.0
COMMAND_TIME_S = 3.5
QUICK = {"duration": 3.0, "command_time": 1.5}
PHASE_STRIDE = 4  # phase curves from every 4th logged tick (2 ms)
CSV_STRIDE = 10  # time series CSV every 10th tick (5 ms)


# --------------------------------------------------------------------------- runs and caching
def gait_configs(quick: bool = False) -> dict[str, WalkConfig]:
    """The WalkConfig of every gait of the figure (quick: gait 1 only, 3 s, command at 1.5 s)."""
    gaits = GAITS[:1] if quick else GAITS
    d, tc = (QUICK["duration"], QUICK["command_time"]) if quick else (DURATION_S, COMMAND_TIME_S)
    return {
        g.name: WalkConfig(
            sagittal=g.sagittal,  # type: ignore[arg-type]
            coronal=g.coronal,  # type: ignore[arg-type]
            velocity=g.velocity,
            duration=d,
            command_time=tc,
        )
        for g in gaits
    }


# --------------------------------------------------------------------------- data
def stance_relative_states(
    model: mujoco.MjModel, log: WalkLog, stride: int = PHASE_STRIDE
) -> dict[str, FloatArray]:
    """COM state relative to the stance foot at every ``stride``-th logged tick from the first step.

    The stance leg of a DSP is the one of the SSP before it (the H-LIP's reference until the switch).
    Returns arrays ``t`` [s], ``stance`` (0 left, 1 right), ``step`` (index of the SSP+DSP the row
    belongs to), ``x`` (COM minus stance ankle, [m]), ``y`` (COM minus stance foot centre, [m]),
    ``vx``, ``vy`` [m/s] (COM velocity).
    """
    walking = np.flatnonzero(log.domain != Domain.STAND)
    empty = np.zeros(0)
    if walking.size == 0:
        return {k: empty for k in ("t", "stance", "step", "x", "y", "vx", "vy")}
    rows = np.arange(walking[0], log.t.size, stride)
    # forward-fill the stance into the DSPs
    stance = log.stance.astype(int).copy()
    last = -1
    for i in range(stance.size):
        if stance[i] >= 0:
            last = stance[i]
        else:
            stance[i] = last
    rows = rows[stance[rows] >= 0]
    st = stance[rows]
    data = mujoco.MjData(model)
    joints = [model.joint(cst.joint(s, cst.FOOT_JOINT)).id for s in cst.SIDES]
    geoms = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
    ankle_x = np.zeros(rows.size)
    foot_y = np.zeros(rows.size)
    for k, (i, s) in enumerate(zip(rows, st, strict=True)):
        data.qpos[:] = log.qpos[i]
        mujoco.mj_kinematics(model, data)
        ankle_x[k] = data.xanchor[joints[s], 0]
        foot_y[k] = data.geom_xpos[geoms[s], 1]
    step = np.cumsum(np.r_[0, np.diff(stance[walking[0] :]) != 0])
    return {
        "t": log.t[rows],
        "stance": st.astype(float),
        "step": step[rows - walking[0]].astype(float),
        "x": log.com_position[rows, 0] - ankle_x,
        "y": log.com_position[rows, 1] - foot_y,
        "vx": log.com_velocity[rows, 0],
        "vy": log.com_velocity[rows, 1],
    }


def orbit_pieces(
    orbit: Orbit, shift: Callable[[Stance], float] = lambda s: 0.0, n: int = 60
) -> tuple[list[Segment], list[Segment]]:
    """The H-LIP orbit as drawn in Fig. 6(a): per stance an SSP arc (``n`` samples) from the
    post-impact state and the DSP segment (constant velocity, seed Eq. 4), both solid, and the
    support-switch jump to the next stance's post-impact state (dashed). ``shift(stance)`` [m] moves
    a stance's pieces (the cP1 virtual stance point back to the real foot)."""
    p = orbit.params
    tau = np.linspace(0.0, p.t_ssp, n)
    tau_d = np.linspace(0.0, p.t_dsp, max(n // 6, 2))
    cont: list[Segment] = []
    jumps: list[Segment] = []
    for s in (Stance.LEFT, Stance.RIGHT):
        b = orbit.stance(s)
        x, v = ssp_flow(p, b.x_post, b.v_post, tau)
        cont.append((np.asarray(x) + shift(s), np.asarray(v)))
        cont.append((b.x_pre + b.v_pre * tau_d + shift(s), np.full(tau_d.size, b.v_pre)))
        nb = orbit.stance(s.other)
        x_end = b.x_pre + b.v_pre * p.t_dsp + shift(s)
        jumps.append((np.array([x_end, nb.x_post + shift(s.other)]), np.array([b.v_pre, nb.v_post])))
    return cont, jumps


def command_function(
    config: WalkConfig, model: mujoco.MjModel, steps: Sequence[dict[str, Any]] = ()
) -> Callable[[float], tuple[float, float]]:
    """The velocity command (vx, vy) [m/s] as a function of time [s] that ``run_walk`` gave the
    controller: the ramp from the controller's own start rule
    (:func:`hlip.robots.cassie.command.command_start_s`, which with ``command_phase`` other than
    "any" reads the lift-offs: the first step at ``stand_time``, then the log's ``steps``)."""
    first = first_stance_of(config.first_stance, config.velocity)
    liftoffs = [(float(config.stand_time), first)]
    liftoffs += [(float(e["t"]), Stance[str(e["stance"]).upper()].other) for e in steps]
    period = config.planner.gait.t_ssp_s + config.planner.gait.t_dsp_s
    t_c = command_start_s(config.velocity, config.command_time, config.command_phase, period, liftoffs)
    return lambda t: ramped_command(config.velocity, config.command_ramp, t_c, t)


@dataclass
class GaitData:
    """Everything Fig. 6 (a)-(e) draws for one gait (SI units)."""

    name: str
    config: WalkConfig
    fell: bool
    t: FloatArray
    com_xy: FloatArray
    velocity_xy: FloatArray
    command_xy: FloatArray
    phase: dict[str, FloatArray]
    phase_segments: dict[str, list[Segment]]
    orbit: dict[str, tuple[list[Segment], list[Segment]]]
    steps: dict[str, FloatArray]
    gait: GaitParams


def _segments(phase: dict[str, FloatArray], xk: str, vk: str) -> list[Segment]:
    out: list[Segment] = []
    if phase["t"].size == 0:
        return out
    for k in np.unique(phase["step"]):
        m = phase["step"] == k
        out.append((phase[xk][m], phase[vk][m]))
    return out


def gait_data(name: str, log: WalkLog, model: mujoco.MjModel) -> GaitData:
    """Turn a walk log into the arrays of Fig. 6 (a)-(e) (orbits of the commanded velocity)."""
    cfg = log.config
    gp = chiral_gait(cfg.planner.gait, first_stance_of(cfg.first_stance, cfg.velocity))  # the planner's
    planner = StepPlanner(gp, cfg.sagittal, cfg.coronal, cfg.velocity)
    phase = stance_relative_states(model, log)
    orbit = {
        "sagittal": orbit_pieces(planner.sagittal.orbit),
        "coronal": orbit_pieces(planner.coronal.orbit, planner.coronal_offset_m),
    }
    command = command_function(log.config, model, log.steps)
    cmd = np.array([command(float(t)) for t in log.t]).reshape(-1, 2)
    ev = log.steps
    keys = ("t", "t_ssp", "t_dsp", "step_length", "step_width")
    steps = {k: np.array([float(e[k]) for e in ev]) for k in keys}
    steps["stance"] = np.array([float(Stance[e["stance"].upper()]) for e in ev])  # Stance values
    steps["desired_step_length"] = np.array([float(e.get("desired_step_length", np.nan)) for e in ev])
    steps["desired_step_width"] = np.array([float(e.get("desired_step_width", np.nan)) for e in ev])
    tl, tw = [], []
    planners: dict[tuple[float, float], StepPlanner] = {}
    t_start = cfg.stand_time  # the step planner takes the (ramped) command at each SSP start
    for e in ev:
        v = command(t_start)
        p = planners.setdefault(v, StepPlanner(gp, cfg.sagittal, cfg.coronal, v))
        t_start = float(e["t"])
        s = Stance[e["stance"].upper()]
        tl.append(p.sagittal.orbit.stance(s).step_length)
        tw.append(p.coronal.orbit.stance(s).step_length + p.coronal_offset_m(s) - p.coronal_offset_m(s.other))
    steps["target_step_length"] = np.array(tl)
    steps["target_step_width"] = np.array(tw)
    steps["index"] = np.arange(len(ev), dtype=float)
    return GaitData(
        name=name,
        config=cfg,
        fell=walk_ended_early(log),
        t=log.t,
        com_xy=log.com_position[:, :2],
        velocity_xy=log.com_velocity[:, :2],
        command_xy=cmd,
        phase=phase,
        phase_segments={
            "sagittal": _segments(phase, "x", "vx"),
            "coronal": _segments(phase, "y", "vy"),
        },
        orbit=orbit,
        steps=steps,
        gait=gp,
    )


# --------------------------------------------------------------------------- figures
def _title(i: int, g: GaitData) -> str:
    vx, vy = g.config.velocity
    fell = " FELL" if g.fell else ""
    return f"({i + 1}) {g.config.name} to ({vx:g}, {vy:g}) m/s{fell}"


def _draw_fig6(data: Sequence[GaitData], quick: bool) -> Figure:
    n = len(data)
    fig = Figure(figsize=(4.3 * n + 0.5, 17.0), layout="constrained")
    axes = fig.subplots(6, n, squeeze=False)
    for j, g in enumerate(data):
        color = COLORS[j % len(COLORS)]
        head = _title(j, g)
        for r, plane in ((0, "sagittal"), (1, "coronal")):
            ax = axes[r, j]
            plot_phase_segments(ax, g.phase_segments[plane], color=color, label="Cassie")
            plot_orbit(ax, *g.orbit[plane])
            style_cassie_phase_axes(ax, plane, title=f"(a) {plane}, {head}")
            ax.legend(fontsize=7, loc="best")
        ax = axes[2, j]
        plot_velocities(ax, g.t, g.velocity_xy, g.command_xy)
        ax.set_title(f"(b) velocity, {head}", fontsize=9)
        ax.legend(fontsize=7, ncols=2)
        ax = axes[3, j]
        plot_positions(ax, g.t, g.com_xy)
        ax.set_title(f"(c) position, {head}", fontsize=9)
        ax.legend(fontsize=7)
        st = g.steps
        ax = axes[4, j]
        plot_domain_durations(
            ax,
            st["index"],
            st["t_ssp"],
            st["t_dsp"],
            nominal_ssp_s=g.gait.t_ssp_s,
            nominal_dsp_s=g.gait.t_dsp_s,
        )
        ax.set_title(f"(d) domain durations, {head}", fontsize=9)
        ax.legend(fontsize=7)
        ax = axes[5, j]
        plot_step_sizes(
            ax,
            st["index"],
            st["step_length"],
            st["step_width"],
            st["target_step_length"],
            st["target_step_width"],
        )
        ax.set_title(f"(e) step sizes, {head}", fontsize=9)
        ax.legend(fontsize=7)
    return fig


def _log_dir(out_dir: Path, quick: bool) -> Path:
    return out_dir / ("logs_quick" if quick else "logs")


def _progress(msg: str) -> None:
    sys.stderr.write(f"cassie figures: {msg}\n")
    sys.stderr.flush()


def _logs(out_dir: Path, quick: bool) -> dict[str, WalkLog]:
    return run_logs(gait_configs(quick), _log_dir(out_dir, quick), progress=_progress)


def _config_json(logs: dict[str, WalkLog], extra: dict[str, Any]) -> dict[str, Any]:
    gaits = {g.name: g for g in GAITS}
    return {
        "gaits": {
            name: {
                "composition": log.config.name,
                "note": GAIT_NOTES.get(name, ""),
                "config": to_dict(log.config),
                "run_key": run_key(log.config),
                "summary": {k: v for k, v in log.summary().items() if k not in ("steps", "config")},
                "fell": walk_ended_early(log),
                "spec": {"sagittal": gaits[name].sagittal, "coronal": gaits[name].coronal},
            }
            for name, log in logs.items()
        },
        **extra,
    }


def make_fig6(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 6 (a)-(e) for the four gaits: ``fig6.png``, ``fig6_timeseries.csv``,
    ``fig6_steps.csv``, ``fig6_orbits.csv`` and ``fig6_config.json`` (configs, choices, summaries)."""
    logs = _logs(out_dir, quick)
    model = load_model(next(iter(logs.values())).config.robot.model)
    data = [gait_data(name, log, model) for name, log in logs.items()]
    fig = _draw_fig6(data, quick)
    png = save_png(fig, out_dir, "fig6", quick)
    ts_rows: list[list[object]] = []
    step_rows: list[list[object]] = []
    orbit_rows: list[list[object]] = []
    for g in data:
        rows = np.arange(0, g.t.size, CSV_STRIDE)
        ts_rows += [
            [
                g.name,
                float(g.t[i]),
                *map(float, g.com_xy[i]),
                *map(float, g.velocity_xy[i]),
                *map(float, g.command_xy[i]),
            ]
            for i in rows
        ]
        st = g.steps
        step_rows += [
            [
                g.name,
                int(st["index"][k]),
                float(st["t"][k]),
                Stance(int(st["stance"][k])).name.lower(),
                float(st["t_ssp"][k]),
                float(st["t_dsp"][k]),
                float(st["step_length"][k]),
                float(st["step_width"][k]),
                float(st["target_step_length"][k]),
                float(st["target_step_width"][k]),
                float(st["desired_step_length"][k]),
                float(st["desired_step_width"][k]),
            ]
            for k in range(st["index"].size)
        ]
        for plane in ("sagittal", "coronal"):
            cont, jumps = g.orbit[plane]
            for kind, segs in (("continuous", cont), ("jump", jumps)):
                for i, (x, v) in enumerate(segs):
                    orbit_rows += [
                        [g.name, plane, "hlip", kind, i, float(a), float(b)]
                        for a, b in zip(x, v, strict=True)
                    ]
            for i, (x, v) in enumerate(g.phase_segments[plane]):
                orbit_rows += [
                    [g.name, plane, "cassie", "step", i, float(a), float(b)]
                    for a, b in zip(x, v, strict=True)
                ]
    out = [
        png,
        write_csv(
            out_dir,
            "fig6_timeseries",
            ("gait", "t_s", "com_x_m", "com_y_m", "vx_mps", "vy_mps", "cmd_vx_mps", "cmd_vy_mps"),
            ts_rows,
        ),
        write_csv(
            out_dir,
            "fig6_steps",
            (
                "gait",
                "step",
                "t_s",
                "stance",
                "t_ssp_s",
                "t_dsp_s",
                "step_length_m",
                "step_width_m",
                "target_step_length_m",
                "target_step_width_m",
                "desired_step_length_m",
                "desired_step_width_m",
            ),
            step_rows,
        ),
        write_csv(
            out_dir,
            "fig6_phase",
            ("gait", "plane", "source", "kind", "segment", "pos_m", "vel_mps"),
            orbit_rows,
        ),
    ]
    cfg = out_dir / "fig6_config.json"
    cfg.write_text(
        json.dumps(_config_json(logs, {"quick": quick, "log_dir": str(_log_dir(out_dir, quick))}), indent=2)
    )
    return [*out, cfg]


def timelapse_times(log: WalkLog, n_frames: int) -> list[float]:
    """``n_frames`` frame times [s], evenly spaced from the command to the end of the log."""
    t0 = min(log.config.command_time, float(log.t[-1]))
    return [float(x) for x in np.linspace(t0, float(log.t[-1]), n_frames)]


TIMELAPSE_CAMERA = {"distance": 3.4, "elevation": -14.0}


def timelapse_camera(log: WalkLog, times: Sequence[float]) -> dict[str, Any]:
    """A fixed camera for the strip: looking at the middle of the pelvis path over ``times``, from
    the side of the commanded direction (azimuth 90 deg + the direction's angle), so the robot moves
    across the frames."""
    idx = np.clip(np.searchsorted(log.t, np.asarray(times, float)), 0, log.t.size - 1)
    p = log.qpos[idx, :3]
    vx, vy = log.config.velocity
    heading = float(np.degrees(np.arctan2(vy, vx))) if (vx or vy) else 0.0
    lookat = [
        float(0.5 * (p[:, 0].min() + p[:, 0].max())),
        float(0.5 * (p[:, 1].min() + p[:, 1].max())),
        0.55,
    ]
    span = float(np.hypot(np.ptp(p[:, 0]), np.ptp(p[:, 1])))
    return {
        **TIMELAPSE_CAMERA,
        "distance": max(TIMELAPSE_CAMERA["distance"], 1.6 * span + 1.5),
        "azimuth": 90.0 + heading,
        "lookat": lookat,
    }


def _quantized_png(rgb: NDArray[np.uint8], path: Path) -> Path:
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(rgb).quantize(colors=256, dither=Image.Dither.NONE).save(path, optimize=True)
    return path


def make_fig6f(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Seed Fig. 6(f): a time-lapse strip per gait (frames from the command to the end of the run,
    fixed camera from the side of the walking direction, :func:`timelapse_camera`),
    ``fig6f_<gait>.png`` each, ``fig6f.png`` all stacked with titles, and ``fig6f.json`` (frame
    times, cameras)."""
    from hlip.sim.video import render_timelapse

    logs = _logs(out_dir, quick)
    model = load_model(next(iter(logs.values())).config.robot.model)
    n_frames, w, h = (3, 120, 140) if quick else (7, 240, 280)
    paths: list[Path] = []
    strips: list[tuple[str, NDArray[np.uint8]]] = []
    meta: dict[str, Any] = {"frame_size_px": [w, h], "gaits": {}}
    for i, (name, log) in enumerate(logs.items()):
        times = timelapse_times(log, n_frames)
        cam = timelapse_camera(log, times)
        strip = render_timelapse(model, log.t, log.qpos, times, width=w, height=h, **cam)
        paths.append(_quantized_png(strip, out_dir / f"fig6f_{name}.png"))
        vx, vy = log.config.velocity
        strips.append(
            (
                f"({i + 1}) {log.config.name} to ({vx:g}, {vy:g}) m/s, t = "
                + ", ".join(f"{t:.1f}" for t in times)
                + " s"
                + (f" (FELL at {log.t[-1]:.1f} s)" if walk_ended_early(log) else ""),
                strip,
            )
        )
        meta["gaits"][name] = {"composition": log.config.name, "times_s": times, "camera": cam}
    fig = Figure(figsize=(n_frames * w / 100, len(strips) * (h / 100 + 0.35)), layout="constrained")
    axes = fig.subplots(len(strips), 1, squeeze=False)[:, 0]
    for ax, (title, strip) in zip(axes, strips, strict=True):
        ax.imshow(strip)
        ax.set_axis_off()
        ax.set_title(title, fontsize=8)
    png = save_png(fig, out_dir, "fig6f", quick)
    js = out_dir / "fig6f.json"
    js.write_text(json.dumps(_config_json(logs, meta), indent=2))
    return [png, *paths, js]


def plot_walk(log: WalkLog, path: str | Path, *, name: str = "walk") -> Path:
    """Fig. 6 (a)-(e) of one run, written to ``path`` (PNG)."""
    model = load_model(log.config.robot.model)
    fig = _draw_fig6([gait_data(name, log, model)], quick=False)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    return out


def video_walk(
    log: WalkLog,
    path: str | Path,
    *,
    fps: float = 30.0,
    width: int = 640,
    height: int = 480,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """MP4 of one run (camera following the pelvis from the side), real-time playback."""
    from hlip.sim.video import write_video

    model = load_model(log.config.robot.model)
    return write_video(path, model, log.t, log.qpos, fps=fps, width=width, height=height, progress=progress)


FIGURES: dict[str, Callable[..., list[Path]]] = {
    "fig6": make_fig6,
    "fig6f": make_fig6f,
}
