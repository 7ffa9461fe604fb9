"""Walking runs: :func:`run_walk` (a :class:`~hlip.sim.walk_config.WalkConfig` tree in, a
:class:`~hlip.sim.log.WalkLog` out) on the one loop :func:`hlip.sim.loop.run_loop`.

Other layers (CLI, videos, figures) build on these names; keep them stable.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hlip.planner import AslipLegProfile, GaitParams
from hlip.robots.cassie import kernels as robot_kernels
from hlip.robots.cassie.controller import CassieController, ControllerConfig, TickInfo
from hlip.robots.cassie.model import load_model, torque_limits_nm
from hlip.robots.observation import Command, Observation
from hlip.sim import rows as row_kernels
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import InekfEstimator, make_estimator
from hlip.sim.estimators import cassie_fused as fused_kernels
from hlip.sim.estimators.evaluation import EstimationMonitor
from hlip.sim.log import WalkLog, WalkRecorder
from hlip.sim.loop import LoopHooks, run_loop, warm_up, warm_up_cached
from hlip.sim.rows import finite_sum
from hlip.sim.walk_config import FALL_HEIGHT_M, Push, WalkConfig

__all__ = [
    "FALL_HEIGHT_M",
    "Push",
    "WalkConfig",
    "WalkLog",
    "controller_config",
    "effective_gait",
    "run_walk",
]


def effective_gait(config: WalkConfig) -> tuple[GaitParams, AslipLegProfile | None]:
    """The gait constants the controller runs with and the aSLIP leg profile (None: ``simple``)."""
    pc = config.planner
    if pc.gait_source != "aslip":
        return pc.gait, None
    from hlip.aslip import get_gait, hlip_params_from_gait
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    gait, _ = get_gait(cassie_aslip_params())  # cached after the first optimization (default_gait_path)
    gp = pc.gait
    if pc.gait_timing == "aslip":
        hp = hlip_params_from_gait(gait)
        gp = dataclasses.replace(gp, t_ssp_s=hp.t_ssp, t_dsp_s=hp.t_dsp)
    return gp, AslipLegProfile.from_gait(gait, mapping=pc.aslip_mapping)


def controller_config(config: WalkConfig, **overrides: Any) -> ControllerConfig:
    """The :class:`ControllerConfig` of a walk: the run's orbits, command and timing, the ``planner``
    node with the effective gait (:func:`effective_gait`), the ``wbc`` node and the leg profile;
    ``overrides`` replace fields of the result."""
    gait, profile = effective_gait(config)
    cfg = ControllerConfig(
        sagittal=config.sagittal,
        coronal=config.coronal,
        velocity=config.velocity,
        command_time_s=config.command_time,
        command_ramp_s=config.command_ramp,
        stand_time_s=config.stand_time,
        sway_time_s=config.sway_time,
        first_stance=config.first_stance,
        command_phase=config.command_phase,
        planner=dataclasses.replace(config.planner, gait=gait),
        wbc=config.wbc,
        leg_profile=profile,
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

    The controller's compiled kernels are run once (:func:`~hlip.sim.loop.warm_up`)
    before the timed loop, so ``wall_s`` and the real-time factor never include compilation.
    """
    model = load_model(config.robot.model)
    if notice is not None and warm_up_cached() is False:  # (what warm_up calls: loop.warm_up_kernels)
        notice(
            "compiling the controller's kernels (about a minute, once per install and CPU; cached in "
            f"{robot_kernels.cache_dir() or 'numba cache'})"
        )
    warm_up(model)
    row_kernels.warm_up()  # the log's and the monitor's compiled rows, the state's check
    if config.estimator.name != "truth":  # its kernels compile (or load) outside the timed loop too
        fused = config.estimator.name == "inekf" and config.estimator.contact.method == "momentum"
        if notice is not None and fused and fused_kernels.cached_on_disk() is False:
            notice("compiling the estimator's kernels (about a minute, once per install and CPU)")
        wb = MujocoBackend(model)
        we = make_estimator(config.estimator, wb)
        we.reset(wb.reset())
        we.update(wb.step(np.zeros(model.nu)))
        if isinstance(we, InekfEstimator) and we.core is not None and we.core.fused is not None:
            we.core.fused.warm_up_tail()  # the switch kernel too (else the first switch compiles it)
    backend = MujocoBackend(model)
    controller = CassieController(model, controller_config(config))
    n = round(config.duration / backend.dt_s)
    rec = WalkRecorder(model, backend, n, log_every)
    pelvis = model.body("cassie-pelvis").id
    d = backend.data
    qpos, xfrc = d.qpos, d.xfrc_applied  # views, taken once (see MujocoBackend)
    fall: list[float] = []
    estimator = make_estimator(config.estimator, backend)
    # an estimator other than truth is scored against the simulator (never fed back to it)
    monitor = EstimationMonitor(model, d, n) if isinstance(estimator, InekfEstimator) else None
    wall0 = time.perf_counter()
    next_report = [1.0]

    # the hooks do per tick only what the run is configured for (pushes, an estimator to score,
    # progress reports): the plain walk logs, checks finiteness and the fall, nothing else
    on_tick: Callable[[int, Observation, Command, TickInfo], None] = rec.tick
    if config.pushes:  # nothing else writes xfrc_applied in this loop

        def on_tick(i: int, obs: Observation, cmd: Command, info: TickInfo) -> None:
            rec.tick(i, obs, cmd, info)
            xfrc[pelvis] = 0.0
            for p in config.pushes:
                if p.t_s <= d.time < p.t_s + p.duration_s:
                    xfrc[pelvis, :3] = p.force_n

    stop_on_fall = config.stop_on_fall
    inekf = estimator if isinstance(estimator, InekfEstimator) else None

    record = monitor.record if monitor is not None and inekf is not None else None

    def after_step(i: int, obs: Observation) -> bool:
        if record is not None and inekf is not None:
            core = inekf.core  # (read once)
            if core is not None:
                record(core, obs)
        if not finite_sum(qpos):  # any NaN or inf in the state
            return True
        # (the observation's time is the simulator's after the step: an MjData property read less)
        if progress is not None and obs.t_s >= next_report[0]:
            progress(float(d.time), float(d.time) / max(time.perf_counter() - wall0, 1e-9))
            next_report[0] += 1.0
        if qpos[2] < FALL_HEIGHT_M:
            if not fall:
                fall.append(float(d.time))
            return stop_on_fall
        return False

    def after_step_plain(i: int, obs: Observation) -> bool:  # after_step without monitor and progress
        if not finite_sum(qpos):
            return True
        if qpos[2] < FALL_HEIGHT_M:
            if not fall:
                fall.append(float(d.time))
            return stop_on_fall
        return False

    plain = monitor is None and progress is None
    hooks = LoopHooks(on_tick, after_step_plain if plain else after_step)
    run_loop(backend, estimator, controller, n, hooks)
    wall = time.perf_counter() - wall0
    scores = monitor.summary(config.stand_time) if monitor is not None else None
    return rec.log(config, torque_limits_nm(model), wall, fall[0] if fall else None, scores)
