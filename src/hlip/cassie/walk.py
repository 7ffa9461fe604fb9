"""Walking runs: :func:`run_walk` (``WalkConfig`` in, ``WalkLog`` out) and the log's save/load.

Other layers (CLI, videos, figures) build on these names; keep them stable.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from hlip.cassie import kernels
from hlip.cassie.backend import MujocoBackend, torque_limits_nm
from hlip.cassie.controller import ControllerConfig, WalkingController, warm_up
from hlip.cassie.gait import AslipLegProfile, AslipMapping, GaitParams
from hlip.cassie.model import load_model
from hlip.cassie.qp import QPWeights
from hlip.errors import InvalidParameter

__all__ = [
    "FALL_HEIGHT_M",
    "SATURATION_RATIO",
    "Push",
    "WalkConfig",
    "WalkLog",
    "controller_config",
    "effective_gait",
    "run_walk",
]

FloatArray = NDArray[np.float64]
FALL_HEIGHT_M = 0.55  # pelvis height below which a run counts as a fall (standing: ~0.95 m)


@dataclass(frozen=True)
class Push:
    """An external force on the pelvis: ``force_n`` (x, y, z) [N] from ``t_s`` for ``duration_s``."""

    t_s: float
    duration_s: float
    force_n: tuple[float, float, float]


@dataclass(frozen=True)
class WalkConfig:
    """One walking run.

    Attributes:
        sagittal, coronal: Orbit kind per plane, "p1" or "p2" (seed compositions sPx-cPy).
        velocity: Commanded (vx, vy) [m/s], applied at ``command_time`` (stepping in place before).
        duration: Simulated time [s].
        command_time: When the velocity command starts [s] (seed: about 3.5 s).
        stand_time: Standing before the first step [s].
        model: MJCF path overriding the Menagerie model (None: the shipped model).
        pushes: External pushes on the pelvis.
        gait_source: "aslip" (default: the stance and DSP leg lengths follow the aSLIP optimized
            gait's physical leg, :class:`hlip.cassie.gait.AslipLegProfile`; the gait comes from
            :func:`hlip.aslip.get_gait`, optimized once, about 2 s, and cached) or "simple" (the legs
            at the nominal length, with a small push-off).
        gait_timing: "cassie" (T_SSP, T_DSP of ``gait``) or "aslip" (T_SSP, T_DSP of the aSLIP gait,
            :func:`hlip.aslip.hlip_params_from_gait`, replace those of ``gait`` at run time; z0 stays
            Cassie's). Only with ``gait_source="aslip"``.
        gait: Gait constants (T_SSP, T_DSP, leg length, step width, ...).
        stop_on_fall: End the run at the first fall.
        velocity_estimate: The planner's H-LIP velocity: "angular-momentum" (whole-robot angular
            momentum about the stance pivot over m z0) or "com" (COM velocity; see docs/cassie.md).
        step_rate_feedforward: Feed the step law's rate past the nominal end of SSP forward to the
            swing foot (:meth:`hlip.cassie.gait.StepPlanner.desired_step_rates`).
        qp: The whole-body QP's formulation (:class:`hlip.cassie.qp.QPWeights`): "tracking" (the
            cost tracks the CLF's own LQR law; the CLF row is inert) or "clf" (the seed's CLF-QP: cost
            on output effort, torques and slack; the CLF decrease row drives the outputs).
    """

    sagittal: Literal["p1", "p2"] = "p2"
    coronal: Literal["p1", "p2"] = "p2"
    velocity: tuple[float, float] = (0.0, 0.0)
    duration: float = 10.0
    command_time: float = 3.5
    stand_time: float = 1.0
    model: str | None = None
    pushes: tuple[Push, ...] = ()
    gait_source: Literal["simple", "aslip"] = "aslip"
    gait_timing: Literal["cassie", "aslip"] = "cassie"
    gait: GaitParams = field(default_factory=GaitParams)
    aslip_mapping: AslipMapping = field(default_factory=AslipMapping)
    stop_on_fall: bool = True
    velocity_estimate: Literal["angular-momentum", "com"] = "angular-momentum"
    step_rate_feedforward: bool = True
    qp: Literal["tracking", "clf"] = "tracking"

    def __post_init__(self) -> None:
        for name in ("sagittal", "coronal"):
            if getattr(self, name) not in ("p1", "p2"):
                raise InvalidParameter(name, getattr(self, name), "'p1' or 'p2'")
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise InvalidParameter("duration", self.duration, "a finite number > 0")
        if not (self.command_time >= 0 and math.isfinite(self.command_time)):
            raise InvalidParameter("command_time", self.command_time, "a finite number >= 0")
        v = tuple(float(x) for x in self.velocity)
        if len(v) != 2 or not all(math.isfinite(x) and abs(x) <= 1.0 for x in v):
            raise InvalidParameter("velocity", self.velocity, "two numbers in [-1, 1] m/s")
        object.__setattr__(self, "velocity", v)
        if self.gait_source not in ("simple", "aslip"):
            raise InvalidParameter("gait_source", self.gait_source, "'simple' or 'aslip'")
        if self.gait_timing not in ("cassie", "aslip"):
            raise InvalidParameter("gait_timing", self.gait_timing, "'cassie' or 'aslip'")
        if self.gait_timing == "aslip" and self.gait_source != "aslip":
            raise InvalidParameter("gait_timing", self.gait_timing, "'cassie' unless gait_source='aslip'")
        if self.velocity_estimate not in ("angular-momentum", "com"):
            raise InvalidParameter("velocity_estimate", self.velocity_estimate, "'angular-momentum' or 'com'")
        if self.qp not in ("tracking", "clf"):
            raise InvalidParameter("qp", self.qp, "'clf' or 'tracking'")

    @property
    def name(self) -> str:
        """Composition label, e.g. ``sP1-cP2``."""
        return f"s{self.sagittal.upper()}-c{self.coronal.upper()}"

    def to_json(self) -> dict[str, Any]:
        """JSON-serialisable dict."""
        return dataclasses.asdict(self)

    @staticmethod
    def from_json(d: dict[str, Any]) -> WalkConfig:
        """Inverse of :meth:`to_json`."""
        d = dict(d)
        d["velocity"] = tuple(d["velocity"])
        d["pushes"] = tuple(Push(p["t_s"], p["duration_s"], tuple(p["force_n"])) for p in d.get("pushes", ()))
        d["gait"] = GaitParams(**d["gait"]) if "gait" in d else GaitParams()
        d["aslip_mapping"] = AslipMapping(**d["aslip_mapping"]) if "aslip_mapping" in d else AslipMapping()
        return WalkConfig(**d)


_ARRAYS = (
    "t",
    "qpos",
    "qvel",
    "torques",
    "domain",
    "stance",
    "com_position",
    "com_velocity",
    "pelvis_height",
    "controller_s",
    "qp_ok",
    "qp_delta",
    "clf_value",
    "clf_active",
)
SATURATION_RATIO = 0.99  # |tau| / limit at or above which a torque counts as saturated


@dataclass
class WalkLog:
    """Record of one run (one row per logged tick).

    Arrays: ``t`` [s], ``qpos``, ``qvel`` (MuJoCo state), ``torques`` [N m] (joint side, actuator
    order), ``domain`` (0 stand, 1 DSP, 2 SSP), ``stance`` (0 left, 1 right, -1 double support),
    ``com_position`` [m], ``com_velocity`` [m/s] (ground truth), ``pelvis_height`` [m],
    ``controller_s`` (controller tick wall time [s]), ``qp_ok`` (QP solved), ``qp_delta`` (CLF slack),
    ``clf_value`` (CLF value V), ``clf_active`` (the CLF decrease row active). ``steps``: one dict
    per support switch (t, stance, step_length, step_width
    (foot centres at the end of DSP), t_ssp, t_dsp, desired_step_length, desired_step_width (commanded
    at touchdown), correction_x, correction_y (model-error compensation), x_pre, vx_pre, y_pre, vy_pre
    (the measured pre-impact H-LIP state of the SSP that ended), step_length_td, step_width_td (the
    realised step at touchdown, in the planner's pivots), tracked_step_length, tracked_step_width (the
    step target the QP tracked on the last SSP tick)). ``wall_s``: wall time of the run [s].
    """

    config: WalkConfig
    t: FloatArray
    qpos: FloatArray
    qvel: FloatArray
    torques: FloatArray
    domain: NDArray[np.int8]
    stance: NDArray[np.int8]
    com_position: FloatArray
    com_velocity: FloatArray
    pelvis_height: FloatArray
    controller_s: FloatArray
    qp_ok: NDArray[np.bool_]
    qp_delta: FloatArray
    clf_value: FloatArray
    clf_active: NDArray[np.bool_]
    steps: list[dict[str, float]]
    torque_limits: FloatArray
    wall_s: float
    qp_failures: list[dict[str, Any]] = field(default_factory=list)
    fall_time_s: float | None = None  # first simulated time with the pelvis below FALL_HEIGHT_M [s]

    def fell(self) -> bool:
        """Whether the pelvis went below :data:`FALL_HEIGHT_M` at any tick (logged or not) or the run
        ended early."""
        short = self.t.size == 0 or self.t[-1] < self.config.duration - 0.01
        return bool(self.fall_time_s is not None or short or np.any(self.pelvis_height < FALL_HEIGHT_M))

    def final_velocity(self, window_s: float = 2.0) -> tuple[float, float]:
        """Mean COM velocity (vx, vy) [m/s] over the last ``window_s``, trimmed to whole strides.

        A P2 gait oscillates with a period of two steps (the lateral velocity swings by ~0.5 m/s), so
        a window that is not a whole number of strides is biased; the window is cut at support
        switches to an even number of steps and the mean is the COM displacement over it divided by
        its duration. Falls back to the plain mean when fewer than two steps lie in the window.
        """
        if self.t.size == 0:
            return (0.0, 0.0)
        t_end = float(self.t[-1])
        ev = [e["t"] for e in self.steps if e["t"] >= t_end - window_s]
        if len(ev) >= 3:
            n = (len(ev) - 1) // 2 * 2
            ta, tb = ev[0], ev[n]
            ia, ib = np.searchsorted(self.t, [ta, tb])
            ib = min(int(ib), self.t.size - 1)
            dt = float(self.t[ib] - self.t[ia])
            if dt > 0:
                dp = self.com_position[ib] - self.com_position[ia]
                return (float(dp[0] / dt), float(dp[1] / dt))
        last = self.t >= t_end - window_s
        v = self.com_velocity[last].mean(axis=0)
        return (float(v[0]), float(v[1]))

    def placement_error_rms(self, after_s: float | None = None) -> dict[str, float]:
        """Touchdown placement error (issue 9): realised step (new pivot minus old at touchdown)
        minus the step target the QP tracked at that moment, rms [m] over the steps from ``after_s``
        (default ``command_time + 2`` s) for step length and step width (0 when no step)."""
        t0 = self.config.command_time + 2.0 if after_s is None else after_s
        ev = [e for e in self.steps if e["t"] >= t0 and "step_length_td" in e]
        if not ev:
            return {"step_length": 0.0, "step_width": 0.0}

        def rms(real: str, tracked: str, desired: str) -> float:
            d = [e[real] - e.get(tracked, e[desired]) for e in ev]
            return float(np.sqrt(np.mean(np.square(d))))

        return {
            "step_length": rms("step_length_td", "tracked_step_length", "desired_step_length"),
            "step_width": rms("step_width_td", "tracked_step_width", "desired_step_width"),
        }

    def clf_active_fraction(self) -> float:
        """Share of the logged SSP ticks with the CLF decrease row active."""
        ssp = self.domain == 2
        return float(np.mean(self.clf_active[ssp])) if np.any(ssp) else 0.0

    def saturation_fraction(self) -> float:
        """Share of the logged ticks with some torque at or above :data:`SATURATION_RATIO` of its
        limit."""
        if not self.torques.size:
            return 0.0
        return float(np.mean(np.max(np.abs(self.torques) / self.torque_limits, axis=1) >= SATURATION_RATIO))

    def summary(self) -> dict[str, Any]:
        """Headline numbers (JSON-serialisable)."""
        t = self.t
        v = self.final_velocity()
        sim_s = float(t[-1] - t[0]) if t.size > 1 else 0.0
        ctl_ms = self.controller_s * 1e3
        return {
            "composition": self.config.name,
            "command": list(self.config.velocity),
            "fell": self.fell(),
            "duration_s": sim_s,
            "final_velocity": [v[0], v[1]],
            "steps": self.steps,
            "n_steps": len(self.steps),
            "max_torque_ratio": float(np.max(np.abs(self.torques) / self.torque_limits))
            if self.torques.size
            else 0.0,
            "controller_ms": {
                "median": float(np.median(ctl_ms)) if ctl_ms.size else 0.0,
                "p99": float(np.percentile(ctl_ms, 99)) if ctl_ms.size else 0.0,
            },
            "realtime_factor": sim_s / self.wall_s if self.wall_s > 0 else 0.0,
            "pelvis_height_min": float(self.pelvis_height.min()) if self.pelvis_height.size else 0.0,
            "qp_failures": int(np.sum(~self.qp_ok)),
            "placement_error_rms": self.placement_error_rms(),
            "clf_active_fraction": self.clf_active_fraction(),
            "saturation_fraction": self.saturation_fraction(),
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``PATH`` (.npz arrays) and ``PATH`` with suffix .json (config, steps, summary)."""
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_suffix(".npz")
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        np.savez_compressed(p, torque_limits=self.torque_limits, **arrays)
        meta = {
            "config": self.config.to_json(),
            "steps": self.steps,
            "wall_s": self.wall_s,
            "qp_failures": self.qp_failures[:100],
            "fall_time_s": self.fall_time_s,
            "summary": {k: v for k, v in self.summary().items() if k != "steps"},
        }
        p.with_suffix(".json").write_text(json.dumps(meta, indent=2))
        return p

    @staticmethod
    def load(path: str | os.PathLike[str]) -> WalkLog:
        """Inverse of :meth:`save`."""
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_suffix(".npz")
        meta = json.loads(p.with_suffix(".json").read_text())
        with np.load(p) as z:
            arrays = {k: z[k] for k in _ARRAYS if k in z}
            arrays.setdefault("clf_active", np.zeros(arrays["t"].shape, bool))  # logs before issue 9
            limits = z["torque_limits"]
        return WalkLog(
            config=WalkConfig.from_json(meta["config"]),
            steps=meta["steps"],
            torque_limits=limits,
            wall_s=float(meta["wall_s"]),
            qp_failures=meta.get("qp_failures", []),
            fall_time_s=meta.get("fall_time_s"),
            **arrays,
        )


def effective_gait(config: WalkConfig) -> tuple[GaitParams, AslipLegProfile | None]:
    """The gait constants the controller runs with and the aSLIP leg profile (None: ``simple``)."""
    if config.gait_source != "aslip":
        return config.gait, None
    from hlip.aslip import get_gait, hlip_params_from_gait

    gait, _ = get_gait()  # cached after the first optimization (default_gait_path)
    gp = config.gait
    if config.gait_timing == "aslip":
        hp = hlip_params_from_gait(gait)
        gp = dataclasses.replace(gp, t_ssp_s=hp.t_ssp, t_dsp_s=hp.t_dsp)
    return gp, AslipLegProfile.from_gait(gait, mapping=config.aslip_mapping)


def controller_config(config: WalkConfig, **overrides: Any) -> ControllerConfig:
    """The :class:`ControllerConfig` of a walk (orbits, command, timing, the effective gait and leg
    profile, the planner's options); ``overrides`` replace fields of the result."""
    gait, profile = effective_gait(config)
    cfg = ControllerConfig(
        sagittal=config.sagittal,
        coronal=config.coronal,
        velocity=config.velocity,
        command_time_s=config.command_time,
        stand_time_s=config.stand_time,
        gait=gait,
        leg_profile=profile,
        velocity_estimate=config.velocity_estimate,
        step_rate_feedforward=config.step_rate_feedforward,
        weights=QPWeights(formulation=config.qp),
    )
    return dataclasses.replace(cfg, **overrides) if overrides else cfg


def run_walk(
    config: WalkConfig,
    *,
    progress: Callable[[float, float], None] | None = None,
    log_every: int = 1,
    notice: Callable[[str], None] | None = None,
) -> WalkLog:
    """Simulate ``config``: stand, step in place, then walk at ``config.velocity`` from
    ``config.command_time``.

    Args:
        progress: Called about every simulated second with (sim time [s], realtime factor so far).
        log_every: Log one tick in ``log_every`` (1: every 0.5 ms tick).
        notice: Called with a one-line message before a long preparation (the first run on a
            machine compiles the controller's kernels).

    The controller's compiled kernels are run once (:func:`~hlip.cassie.controller.warm_up`)
    before the timed loop, so ``wall_s`` and the real-time factor never include compilation.
    """
    model = load_model(config.model)
    if notice is not None and kernels.cached_on_disk() is False:
        notice("compiling the controller's kernels (first run on this machine only, about 30 s)")
    warm_up(model)
    backend = MujocoBackend(model)
    controller = WalkingController(model, controller_config(config))
    obs = backend.reset()
    n = round(config.duration / backend.dt_s)
    n_log = (n + log_every - 1) // log_every
    nq, nv, nu = model.nq, model.nv, model.nu
    rec: dict[str, Any] = {
        "t": np.zeros(n_log),
        "qpos": np.zeros((n_log, nq)),
        "qvel": np.zeros((n_log, nv)),
        "torques": np.zeros((n_log, nu)),
        "domain": np.zeros(n_log, np.int8),
        "stance": np.zeros(n_log, np.int8),
        "com_position": np.zeros((n_log, 3)),
        "com_velocity": np.zeros((n_log, 3)),
        "pelvis_height": np.zeros(n_log),
        "controller_s": np.zeros(n_log),
        "qp_ok": np.zeros(n_log, bool),
        "qp_delta": np.zeros(n_log),
        "clf_value": np.zeros(n_log),
        "clf_active": np.zeros(n_log, bool),
    }
    steps: list[dict[str, float]] = []
    failures: list[dict[str, Any]] = []
    pelvis = model.body("cassie-pelvis").id
    d = backend.data
    fall_time_s: float | None = None
    wall0 = time.perf_counter()
    next_report = 1.0
    k = 0
    for i in range(n):
        cmd, info = controller.step(obs)
        if info.step_event is not None:
            steps.append(info.step_event)
        if info.qp is not None and not info.qp.ok and len(failures) < 1000:
            failures.append({"t": obs.t_s, "status": info.qp.status})
        d.xfrc_applied[pelvis] = 0.0
        for p in config.pushes:
            if p.t_s <= d.time < p.t_s + p.duration_s:
                d.xfrc_applied[pelvis, :3] = p.force_n
        if i % log_every == 0:
            rec["t"][k] = d.time
            rec["qpos"][k] = d.qpos
            rec["qvel"][k] = d.qvel
            rec["torques"][k] = cmd.torques_nm
            rec["domain"][k] = info.domain
            rec["stance"][k] = info.stance
            rec["com_position"][k] = backend.com_in_world_m()
            rec["com_velocity"][k] = backend.com_velocity_in_world_m_s()
            rec["pelvis_height"][k] = d.qpos[2]
            rec["controller_s"][k] = info.tick_s
            rec["qp_ok"][k] = info.qp.ok if info.qp is not None else True
            rec["qp_delta"][k] = info.qp.delta if info.qp is not None else 0.0
            if info.qp is not None:
                rec["clf_value"][k] = info.qp.problem.V
                rec["clf_active"][k] = info.qp.clf_active
            k += 1
        obs = backend.step(cmd.torques_nm)
        if not np.all(np.isfinite(d.qpos)):
            break
        if progress is not None and d.time >= next_report:
            progress(float(d.time), float(d.time) / max(time.perf_counter() - wall0, 1e-9))
            next_report += 1.0
        if d.qpos[2] < FALL_HEIGHT_M:
            if fall_time_s is None:
                fall_time_s = float(d.time)
            if config.stop_on_fall:
                break
    wall = time.perf_counter() - wall0
    arrays = {key: val[:k] for key, val in rec.items()}

    return WalkLog(
        config=config,
        steps=steps,
        torque_limits=torque_limits_nm(model),
        wall_s=wall,
        qp_failures=failures,
        fall_time_s=fall_time_s,
        **arrays,
    )
