"""The touchdown and lift-off ticks: thread CPU of each block of ``CassieController.step`` on those
ticks of a closed-loop walk (``--duration`` s: stand 1 s, step in place, ``--velocity`` from
t = 2 s; the ticks after 2.5 s), against the other walking ticks, and
``StepPlanner.record_touchdown`` hot: the walk's touchdowns replayed 10 x on copies of the
planner, the median call. Blocks (medians over the ticks of each class): the kinematics, the
domain machine, ``_record_touchdown`` and inside it the planner's ``record_touchdown``,
``_start_ssp`` and the planner's ``set_velocity`` (the command ramp), the fused tick and its
compiled call. Works on trees before the seventh round of issue 12 too (docs/cassie.md,
*Performance*).

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_touchdown.py [--duration 8]
    PYTHONPATH=<baseline>/src .venv/bin/python benchmarks/bench_touchdown.py   # the baseline
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from collections.abc import Callable
from typing import Any

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from hlip.robots.cassie import controller as cm  # noqa: E402
from hlip.robots.cassie import load_model  # noqa: E402
from hlip.sim.backend import MujocoBackend  # noqa: E402
from hlip.sim.loop import warm_up  # noqa: E402
from hlip.sim.walk import WalkConfig, controller_config  # noqa: E402


def _wrap(obj: Any, name: str, label: str, cur: dict[str, int]) -> Callable[..., Any]:
    fn = getattr(obj, name)
    clock = time.thread_time_ns

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        out = fn(*args, **kwargs)
        cur[label] = cur.get(label, 0) + clock() - t0
        return out

    setattr(obj, name, wrapper)
    return fn


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=8.0)
    p.add_argument("--velocity", type=float, nargs=2, default=(0.2, 0.0))
    a = p.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    model = load_model()
    warm_up(model)
    backend = MujocoBackend(model)
    obs = backend.reset()
    cfg = controller_config(WalkConfig(velocity=tuple(a.velocity), command_time=2.0))
    ctl = cm.CassieController(model, cfg)
    pl = ctl.planner
    pristine = copy.deepcopy(pl)
    cur: dict[str, int] = {}
    for name in ("_record_touchdown", "_start_ssp", "_fused_tick"):
        if hasattr(ctl, name):
            _wrap(ctl, name, name, cur)
    _wrap(ctl.kin, "update", "kinematics", cur)
    _wrap(ctl.phases, "update", "domain machine", cur)
    tk = getattr(cm, "tick_kernels", None)
    originals = (tk.ssp_tick, tk.dsp_tick) if tk is not None else None
    if tk is not None:
        _wrap(tk, "ssp_tick", "compiled call", cur)
        _wrap(tk, "dsp_tick", "compiled call", cur)
    seen: list[tuple[str, tuple[Any, ...]]] = []  # the planner's events in order, for the replay
    record, set_velocity = pl.record_touchdown, pl.set_velocity

    def recorded(*args: Any) -> None:
        seen.append(("record_touchdown", args))
        record(*args)

    def velocity(v: tuple[float, float]) -> None:
        seen.append(("set_velocity", (v,)))
        set_velocity(v)

    pl.record_touchdown = recorded  # type: ignore[method-assign,assignment]
    pl.set_velocity = velocity  # type: ignore[method-assign,assignment]
    _wrap(pl, "record_touchdown", "planner.record_touchdown", cur)
    _wrap(pl, "set_velocity", "planner.set_velocity", cur)
    rows: dict[str, list[dict[str, int]]] = {"touchdown": [], "lift-off": [], "other walking": []}
    try:
        for _ in range(round(a.duration / model.opt.timestep)):
            domain = ctl.domain.name
            cur.clear()
            t0 = time.thread_time_ns()
            cmd, info = ctl.step(obs)
            cur["tick"] = time.thread_time_ns() - t0
            obs = backend.step(cmd.torques_nm)
            if obs.t_s < 2.5:
                continue
            new = info.domain.name
            kind = {("SSP", "DSP"): "touchdown", ("DSP", "SSP"): "lift-off"}.get((domain, new))
            if kind is None and new != "STAND":
                kind = "other walking"
            if kind is not None:
                rows[kind].append(dict(cur))
    finally:
        if tk is not None and originals is not None:
            tk.ssp_tick, tk.dsp_tick = originals
    print(f"thread CPU medians [us], load {os.getloadavg()[0]:.2f}")
    for kind, v in rows.items():
        keys = sorted({k for r in v for k in r})
        med = {k: round(float(np.median([r.get(k, 0) for r in v])) / 1e3, 1) for k in keys}
        print(f"  {kind} ({len(v)} ticks): {med}")
    times = []
    for _ in range(10):
        planner = copy.deepcopy(pristine)
        for name, args in seen:
            t0 = time.thread_time_ns()
            getattr(planner, name)(*args)
            if name == "record_touchdown":
                times.append(time.thread_time_ns() - t0)
    n_td = sum(name == "record_touchdown" for name, _ in seen)
    print(
        f"record_touchdown hot (the walk's {n_td} touchdowns replayed x 10): "
        f"median {np.median(times) / 1e3:.1f} us"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
