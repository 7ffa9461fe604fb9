"""Where a tick of the default walk goes: ``hlip cassie walk --velocity 0.5 0`` (InEKF on noisy
sensors, every tick logged, the estimation monitor) with a timer on each part of the loop.

    MENAGERIE_ROOT=../shared/menagerie taskset -c 1 .venv/bin/python benchmarks/bench_walk_parts.py \\
        [--duration 10] [--plain 1] [--json] [-- more walk options, e.g. --estimator truth]

One :func:`hlip.sim.walk.run_walk` of the CLI's configuration (``WalkConfig`` from the walk options,
as ``hlip cassie walk`` builds it, with the CLI's progress callback) runs with ``time.perf_counter_ns``
wrappers (each sample appended to a list; a wrapper's own cost, printed as ``timer``, is about
0.1-0.3 us and falls in the part around it) on:

* ``controller`` (``CassieController.step``), ``log`` (``WalkRecorder.tick``, the ``on_tick`` hook),
* ``advance`` (``MujocoBackend.advance``; ``step`` where the loop calls it) and ``mj_step`` inside it,
  ``advance_rest`` (advance minus mj_step: the torque clipping, the call),
* ``sense`` (``InekfEstimator.sense``; ``update`` for another estimator),
* ``monitor`` (``EstimationMonitor.record``) and ``after_rest`` (the ``after_step`` hook minus the
  monitor: the finiteness and fall checks, the progress line),
* ``rest``: the tick's wall (from one controller call to the next) minus all the above: the loop's
  own Python (``run_loop``), the hooks' calls and the timers' overhead.

Only the timed loop's ticks are kept (not the warm-ups'). Printed: per part the median, mean and
99th percentile [us] and the mean's share of the tick; the instrumented wall per tick (median, mean
[us]); then ``--plain`` uninstrumented runs (``run_walk`` as the CLI runs it): their wall per tick
[us] and ``realtime_factor``. Pin to one core (``taskset -c 1``) and compare only runs of one sitting.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hlip.apps.cassie_args import resolve_walk_config
from hlip.cli import build_parser
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.sim import backend as backend_module
from hlip.sim import walk as walk_module
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import InekfEstimator
from hlip.sim.estimators.evaluation import EstimationMonitor
from hlip.sim.estimators.truth import TruthEstimator
from hlip.sim.log import WalkRecorder
from hlip.sim.loop import LoopHooks, warm_up
from hlip.sim.walk import WalkConfig, run_walk

PARTS = ("controller", "log", "advance", "mj_step", "advance_rest", "sense", "monitor", "after_rest", "rest")
_ns = time.perf_counter_ns


def _progress(t: float, rtf: float) -> None:  # the CLI's progress line
    sys.stderr.write(f"hlip cassie walk: t = {t:.1f} s, realtime factor {rtf:.2f}\n")
    sys.stderr.flush()


def _wrap(fn: Callable[..., Any], sink: list[int], on: list[bool]) -> Callable[..., Any]:
    """``fn`` with its wall time [ns] appended to ``sink`` while ``on[0]``."""

    def timed(*args: Any) -> Any:
        t0 = _ns()
        out = fn(*args)
        if on[0]:
            sink.append(_ns() - t0)
        return out

    return timed


def profile(tree: WalkConfig) -> dict[str, Any]:
    """One instrumented ``run_walk`` of ``tree``: per part median / mean / p99 [us]."""
    raw: dict[str, list[int]] = {k: [] for k in ("controller", "log", "advance", "mj_step", "sense")}
    raw.update(monitor=[], after=[], starts=[])
    on = [False]
    ctl_step = CassieController.step

    def controller_step(self: Any, obs: Any) -> Any:  # also stamps the tick's start
        t0 = _ns()
        out = ctl_step(self, obs)
        if on[0]:
            raw["starts"].append(t0)
            raw["controller"].append(_ns() - t0)
        return out

    sense = "sense" if hasattr(InekfEstimator, "sense") else "update"
    advance = "advance" if hasattr(MujocoBackend, "advance") and sense == "sense" else "step"
    if tree.estimator.name == "truth":
        advance, sense = "step", "update"
    est_cls = TruthEstimator if tree.estimator.name == "truth" else InekfEstimator
    loop = walk_module.run_loop

    def run_loop(backend: Any, estimator: Any, controller: Any, n: int, hooks: Any = None, **kw: Any) -> Any:
        after = hooks.after_step if hooks is not None else None
        timed_after = _wrap(after, raw["after"], on) if after is not None else None
        on[0] = True
        try:
            return loop(backend, estimator, controller, n, LoopHooks(hooks.on_tick, timed_after), **kw)
        finally:
            on[0] = False
            raw["starts"].append(_ns())  # the end of the last tick

    patches: list[tuple[Any, str, Any]] = [
        (CassieController, "step", controller_step),
        (WalkRecorder, "tick", _wrap(WalkRecorder.tick, raw["log"], on)),
        (MujocoBackend, advance, _wrap(getattr(MujocoBackend, advance), raw["advance"], on)),
        (backend_module.mujoco, "mj_step", _wrap(backend_module.mujoco.mj_step, raw["mj_step"], on)),
        (est_cls, sense, _wrap(getattr(est_cls, sense), raw["sense"], on)),
        (EstimationMonitor, "record", _wrap(EstimationMonitor.record, raw["monitor"], on)),
        (walk_module, "run_loop", run_loop),
    ]
    saved = [(obj, attr, getattr(obj, attr)) for obj, attr, _ in patches]
    for obj, attr, fn in patches:
        setattr(obj, attr, fn)
    try:
        log = run_walk(tree, progress=_progress)
    finally:
        for obj, attr, fn in saved:
            setattr(obj, attr, fn)
    n = len(raw["controller"])
    us = {k: np.asarray(v, dtype=float)[:n] * 1e-3 for k, v in raw.items() if k != "starts"}
    tick = np.diff(np.asarray(raw["starts"], dtype=float)) * 1e-3
    z = np.zeros(n)
    parts = {
        "controller": us["controller"],
        "log": us["log"] if us["log"].size == n else z,
        "advance": us["advance"],
        "mj_step": us["mj_step"],
        "advance_rest": us["advance"] - us["mj_step"],
        "sense": us["sense"],
        "monitor": us["monitor"] if us["monitor"].size == n else z,
        "after_rest": us["after"] - (us["monitor"] if us["monitor"].size == n else z),
    }
    top = ("controller", "log", "advance", "sense", "after")
    parts["rest"] = tick - sum(us[k] if us[k].size == n else z for k in top)
    out: dict[str, Any] = {"ticks": n, "final_velocity": list(log.final_velocity())}
    out["parts_us"] = {
        k: {"median": float(np.median(v)), "mean": float(np.mean(v)), "p99": float(np.percentile(v, 99))}
        for k, v in parts.items()
    }
    out["tick_us"] = {"median": float(np.median(tick)), "mean": float(np.mean(tick))}
    out["timer_us"] = _timer_cost()
    return out


def _timer_cost() -> float:
    """A wrapper's own cost [us]: a wrapped no-op's call minus the no-op's, median of 20000."""

    def noop(*a: Any) -> None:
        return None

    w = _wrap(noop, [], [False])
    a, b = [], []
    for _ in range(20000):
        t0 = _ns()
        noop(1)
        t1 = _ns()
        w(1)
        t2 = _ns()
        a.append(t1 - t0)
        b.append(t2 - t1)
    return float((np.median(b) - np.median(a)) * 1e-3)


def plain(tree: WalkConfig) -> dict[str, float]:
    """An uninstrumented ``run_walk`` as the CLI runs it: wall per tick [us], realtime factor."""
    log = run_walk(tree, progress=_progress)
    s = log.summary()
    return {
        "tick_us": log.wall_s / log.t.size * 1e6,
        "realtime_factor": s["realtime_factor"],
        "final_velocity_x": s["final_velocity"][0],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--plain", type=int, default=1, help="uninstrumented runs after the profile")
    p.add_argument("--json", action="store_true")
    p.add_argument("walk", nargs="*", help="hlip cassie walk options (after --)")
    a = p.parse_args(argv)
    walk_args = build_parser().parse_args(["cassie", "walk", "--velocity", "0.5", "0", *a.walk])
    tree = resolve_walk_config(walk_args)
    if a.duration != tree.duration:
        from dataclasses import replace

        tree = replace(tree, duration=a.duration)
    warm_up(load_model(tree.robot.model))
    res = profile(tree)
    res["plain"] = [plain(tree) for _ in range(a.plain)]
    res["load_average_1min"] = os.getloadavg()[0]
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    load, timer = res["load_average_1min"], res["timer_us"]
    print(f"load average (1 min) {load:.2f}; {res['ticks']} ticks; timer {timer:.2f} us")
    tick = res["tick_us"]
    print(f"{'part':13s} {'median':>8s} {'mean':>8s} {'p99':>8s} {'share':>6s}  [us]")
    for k, v in res["parts_us"].items():
        share = v["mean"] / tick["mean"]
        print(f"{k:13s} {v['median']:8.1f} {v['mean']:8.1f} {v['p99']:8.1f} {share:6.1%}")
    print(f"{'tick (wall)':13s} {tick['median']:8.1f} {tick['mean']:8.1f}")
    for r in res["plain"]:
        rtf = r["realtime_factor"]
        print(f"plain run_walk: wall per tick {r['tick_us']:.1f} us, realtime_factor {rtf:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
