"""The one simulation loop: backend -> estimator -> controller -> backend, for every caller.

``run_loop(backend, estimator, controller, n_ticks, hooks)`` is what ``hlip cassie walk``
(:func:`hlip.sim.walk.run_walk`), the interactive viewer, the push experiments (through
``run_walk``), :func:`warm_up` and ``benchmarks/bench_cassie.py`` run. Per tick: the controller maps
the estimator's observation to torques; ``hooks.on_tick`` sees them before the physics step (logging,
external forces), the backend steps, ``hooks.after_step`` may end the run (a fall, a non-finite
state).

An estimator that reads the simulation itself (``sense()``: one tick from the backend's sensor
data, as :class:`~hlip.sim.estimators.cassie_inekf.InekfEstimator` does) on a backend that can step
without a sample (``advance(torques)``: :class:`~hlip.sim.backend.MujocoBackend`) skips the
backend's sample, which it would not read: ``estimator.sense()`` after ``backend.advance``, the
same tick as ``estimator.update(backend.step(...))`` without the sample's copies.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco

from hlip import numba_cache
from hlip.planner import compensation_kernel
from hlip.robots.cassie import kernels as robot_kernels
from hlip.robots.cassie import ssp_setup, switch_kernels, tick_kernels
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.robots.observation import Command, Observation
from hlip.sim import backend as backend_kernels
from hlip.sim import rows as row_kernels
from hlip.sim.backend import Backend, MujocoBackend
from hlip.sim.estimators import Estimator, TruthEstimator
from hlip.wbc.solvers import dual_active_set

__all__ = ["Controller", "LoopHooks", "run_loop", "warm_up", "warm_up_cached", "warm_up_kernels"]


class Controller(Protocol):
    """A controller of the loop: one observation in, torques and a tick record out."""

    def step(self, obs: Observation) -> tuple[Command, Any]:
        """One control tick."""
        ...


@dataclass(frozen=True)
class LoopHooks:
    """Callbacks of :func:`run_loop` (each optional).

    Attributes:
        on_tick: ``(i, obs, command, info)`` after the controller, before the physics step.
        after_step: ``(i, obs) -> stop`` after the physics step; True ends the loop.
    """

    on_tick: Callable[[int, Observation, Command, Any], None] | None = None
    after_step: Callable[[int, Observation], bool] | None = None


def run_loop(
    backend: Backend,
    estimator: Estimator,
    controller: Controller,
    n_ticks: int,
    hooks: LoopHooks | None = None,
    *,
    first: Observation | None = None,
) -> tuple[int, Observation]:
    """Run ``n_ticks`` control ticks (fewer when ``hooks.after_step`` stops the loop).

    Args:
        first: The observation to start from (default: ``backend.reset()`` through
            ``estimator.reset``); continuing a run passes the last one back.

    Returns:
        (ticks run, the last observation).
    """
    obs = estimator.reset(backend.reset()) if first is None else first
    on_tick = hooks.on_tick if hooks is not None else None
    after_step = hooks.after_step if hooks is not None else None
    sense = getattr(estimator, "sense", None)
    advance = getattr(backend, "advance", None)
    if sense is not None and advance is not None:  # the estimator reads the simulation itself
        for i in range(n_ticks):
            cmd, info = controller.step(obs)
            if on_tick is not None:
                on_tick(i, obs, cmd, info)
            advance(cmd.torques_nm)
            obs = sense()
            if after_step is not None and after_step(i, obs):
                return i + 1, obs
        return n_ticks, obs
    for i in range(n_ticks):
        cmd, info = controller.step(obs)
        if on_tick is not None:
            on_tick(i, obs, cmd, info)
        obs = estimator.update(backend.step(cmd.torques_nm))
        if after_step is not None and after_step(i, obs):
            return i + 1, obs
    return n_ticks, obs


_warmed_up = False


def warm_up(model: mujoco.MjModel) -> float:
    """Run every compiled kernel of the tick once, so that numba compiles them (first run on a
    machine, tens of seconds) or loads them from its cache (``__pycache__``) before a timed loop.

    Throwaway controllers and simulators go through two standing ticks and one SSP tick (every
    kernel with the argument types of the real ticks): the default fused tick's
    (:mod:`hlip.robots.cassie.tick_kernels`) and the reference path's (``fused=False``, which the
    other QP solvers and the Python-amended target options take). Once per process; returns the
    seconds taken (0 when already done).
    """
    global _warmed_up
    if _warmed_up:
        return 0.0
    t0 = time.perf_counter()
    for fused in (True, False):
        ctl = CassieController(model, ControllerConfig(stand_time_s=0.001, sway_time_s=0.0005), fused=fused)
        run_loop(MujocoBackend(model), TruthEstimator(), ctl, 3)
    _warmed_up = True
    return time.perf_counter() - t0


def warm_up_kernels() -> tuple[Any, ...]:
    """The compiled kernels that :func:`warm_up` and :func:`hlip.sim.rows.warm_up` call from Python
    (numba dispatchers): the kinematics, the fused ticks and the SSP scalars, the reference path's
    outputs, targets and rows, the QP's build and solve, the touchdown and the lift-off, the
    backend's copies, the log's and the monitor's rows. Each embeds the kernels it calls, so once
    these are in numba's cache a run compiles nothing (tests/test_kernel_cache_notice.py checks
    that this is the set those two functions leave compiled in a fresh process)."""
    k = robot_kernels
    return (
        k.kinematics_update_table, k.ssp_outputs, k.ssp_targets, k.dsp_outputs, k.dsp_targets,
        k.contact_rows, k.loop_rows, tick_kernels.ssp_tick, tick_kernels.dsp_tick,
        ssp_setup.ssp_scalars, switch_kernels.liftoff, compensation_kernel.touchdown,
        dual_active_set.build_solve, backend_kernels._ctrl_into, backend_kernels._sample_into,
        row_kernels.finite_sum, row_kernels.log_row, row_kernels.monitor_row,
    )  # fmt: skip


def warm_up_cached() -> bool | None:
    """Whether numba's on-disk cache holds every one of :func:`warm_up_kernels` for this source,
    numba and CPU (False: the first :func:`warm_up` compiles them, about a minute; None: numba's
    internals changed and it cannot tell). What the walk's "compiling" notice asks."""
    return numba_cache.cached_on_disk(warm_up_kernels())
