"""Where the tick's time goes, block by block: thread CPU time per tick of each part of
``CassieController.step`` on a closed-loop walk (``--duration`` s: stand 1 s, step in place,
``--velocity`` from t = 2 s, as ``benchmarks/bench_cassie.py``).

Each block is wrapped with a ``time.thread_time_ns`` timer (inclusive of what it calls; a wrapper
adds ~0.2-0.4 us, counted in its block): the kinematics update (compiled), the domain machine
(with the touchdown test), the SSP / DSP targets and inside them the outputs kernel, the aSLIP
profile, the H-LIP state, the planner's step law (``StepPlanner.desired_steps_into``, the
compiled one, or ``desired_steps`` on a tree without it; every ``planner.decimation``-th SSP
tick) and its rate, the target kernel; the contact rows, the QP build + solve (compiled).
``glue`` is the tick less the blocks (attribute lookups, QPInputs and TickInfo, the loop rows
call, the weights look-up). With the fused tick (the default; ``--reference``: the controller's
reference path) the blocks are the kinematics, the domain machine and ``_fused_tick``, inside it
the targets' Python (``_ssp_setup`` / ``_dsp_setup``), the compiled call
(``tick_kernels.ssp_tick`` / ``dsp_tick``) and the result. Printed per block: calls, us per call
(mean), us per tick (total / ticks) and the share of the tick; then the slowest 1 % of the ticks
by class (standing, SSP, SSP with the step law, DSP, the domain-switch ticks) against each class's
share of all ticks.

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_tick_python.py \
        [--duration 3] [--velocity VX VY]
    PYTHONPATH=<baseline>/src .venv/bin/python benchmarks/bench_tick_python.py   # the baseline
"""

from __future__ import annotations

import argparse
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


def _wrap(fn: Callable[..., Any], acc: dict[str, list[int]], name: str) -> Callable[..., Any]:
    rec = acc.setdefault(name, [0, 0])
    clock = time.thread_time_ns

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        out = fn(*args, **kwargs)
        rec[0] += clock() - t0
        rec[1] += 1
        return out

    return wrapper


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=3.0)
    p.add_argument("--velocity", type=float, nargs=2, default=(0.2, 0.0))
    p.add_argument(
        "--reference",
        action="store_true",
        help="the controller's reference path (fused=False; trees with it)",
    )
    a = p.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    model = load_model()
    warm_up(model)
    acc: dict[str, list[int]] = {}
    # module-level callees of the controller
    for name in ("ssp_outputs", "build_and_solve"):
        setattr(cm, name, _wrap(getattr(cm, name), acc, name))
    kern = cm.kernels
    orig_kernel = kern.ssp_targets
    kern.ssp_targets = _wrap(orig_kernel, acc, "kernels.ssp_targets")
    tk = getattr(cm, "tick_kernels", None)  # the fused tick (trees with it)
    orig_tick = (tk.ssp_tick, tk.dsp_tick) if tk is not None else None
    if tk is not None:
        tk.ssp_tick = _wrap(orig_tick[0], acc, "tick_kernels.ssp_tick")
        tk.dsp_tick = _wrap(orig_tick[1], acc, "tick_kernels.dsp_tick")
        cm.make_result = _wrap(cm.make_result, acc, "make_result")
    try:
        backend = MujocoBackend(model)
        obs = backend.reset()
        cfg = controller_config(WalkConfig(velocity=tuple(a.velocity), command_time=2.0))
        ctl = cm.CassieController(model, cfg, **({"fused": False} if a.reference else {}))
        ctl.kin.update = _wrap(ctl.kin.update, acc, "kin.update")
        ctl.phases.update = _wrap(ctl.phases.update, acc, "phases.update")
        names = ("_ssp_targets", "_dsp_targets", "_contact_rows", "_hlip_state", "_start_ssp")
        names += ("_fused_tick", "_ssp_setup", "_dsp_setup", "_fused_set")
        for name in names:
            if hasattr(ctl, name):
                setattr(ctl, name, _wrap(getattr(ctl, name), acc, name))
        if ctl.cfg.leg_profile is not None:
            prof = ctl.cfg.leg_profile
            object.__setattr__(ctl.cfg, "leg_profile", _Prof(prof, acc))
        pl = ctl.planner
        # desired_steps_into: the compiled step law (trees without it call desired_steps)
        for name in ("desired_steps", "desired_steps_into", "desired_step_rates", "record_touchdown"):
            if hasattr(pl, name):
                setattr(pl, name, _wrap(getattr(pl, name), acc, "planner." + name))
        # trees whose SSP scalars are one compiled call (ssp_setup.ssp_scalars) evaluate the step
        # law inside it: its plan_due argument says which ticks do
        due = [0]
        if hasattr(ctl, "_ssp_scalars"):
            scalars0 = ctl._ssp_scalars

            def _scalars(tab, ts, start, last, plan_due, rate_zero, side):  # type: ignore[no-untyped-def]
                due[0] += bool(plan_due)
                return scalars0(tab, ts, start, last, plan_due, rate_zero, side)

            ctl._ssp_scalars = _scalars
        step = _wrap(ctl.step, acc, "tick")
        law = acc[
            "planner.desired_steps_into" if "planner.desired_steps_into" in acc else "planner.desired_steps"
        ]
        ssp = acc["_ssp_setup" if getattr(ctl, "fused", False) else "_ssp_targets"]
        per_tick: dict[str, list[int]] = {"with": [], "without": []}
        # every tick's CPU time and class (for the slowest 1 %): domain, step-law tick, event tick
        classes: list[tuple[int, str]] = []
        n = round(a.duration / model.opt.timestep)
        for _ in range(n):
            n_law, n_due, n_ssp, t0 = law[1], due[0], ssp[1], acc["tick"][0]
            domain, stance = ctl.domain, ctl.stance
            cmd, info = step(obs)
            obs = backend.step(cmd.torques_nm)
            dt = acc["tick"][0] - t0
            with_law = law[1] > n_law or due[0] > n_due
            if ssp[1] > n_ssp:
                per_tick["with" if with_law else "without"].append(dt)
            if info.domain != domain or (info.domain.name == "SSP" and ctl.stance != stance):
                kind = "switch"  # a touchdown or a lift-off (or the first step)
            elif info.domain.name == "SSP":
                kind = "SSP, step law" if with_law else "SSP"
            else:
                kind = info.domain.name
            classes.append((dt, kind))
    finally:
        kern.ssp_targets = orig_kernel
        if tk is not None and orig_tick is not None:
            tk.ssp_tick, tk.dsp_tick = orig_tick
    ticks = acc["tick"][1]
    tick_ns = acc["tick"][0]
    top = ("kin.update", "phases.update", "_ssp_targets", "_dsp_targets", "_contact_rows", "build_and_solve")
    top += ("_fused_tick",)
    glue = tick_ns - sum(acc[k][0] for k in top if k in acc)
    print(
        f"ticks {ticks}, tick mean {tick_ns / ticks / 1e3:.2f} us (thread CPU), load {os.getloadavg()[0]:.2f}"
    )
    print(f"{'block':32s} {'calls':>6s} {'us/call':>8s} {'us/tick':>8s} {'share':>6s}")
    rows = [(k, v) for k, v in acc.items() if k != "tick" and v[1]] + [
        ("glue (tick - top blocks)", [glue, ticks])
    ]
    for k, (ns, c) in rows:
        ind = "" if k in top or k.startswith("glue") else "  "
        print(f"{ind + k:32s} {c:6d} {ns / c / 1e3:8.2f} {ns / ticks / 1e3:8.2f} {ns / tick_ns:6.1%}")
    for k, v in per_tick.items():
        q = np.percentile(np.asarray(v, float) / 1e3, [50, 99])
        print(f"SSP ticks {k} the step law: {len(v)}, median {q[0]:.1f} us, p99 {q[1]:.1f} us")
    # the slowest 1 % by class, against each class's share of all ticks
    times = np.asarray([c[0] for c in classes], float) / 1e3
    p99 = float(np.percentile(times, 99))
    print(f"slowest 1 % (CPU >= p99 {p99:.1f} us) by class: count there / share of all ticks, class median")
    for kind in ("STAND", "SSP", "SSP, step law", "DSP", "switch"):
        mine = np.asarray([c[0] for c in classes if c[1] == kind], float) / 1e3
        if mine.size:
            slow = int((mine >= p99).sum())
            print(f"  {kind:14s} {slow:4d} / {mine.size / times.size:6.1%}, median {np.median(mine):7.1f} us")
    return 0


class _Prof:
    """The aSLIP leg profile with its ``stance`` timed (the config node is frozen: a proxy)."""

    def __init__(self, prof: Any, acc: dict[str, list[int]]) -> None:
        self._p = prof
        self.stance = _wrap(prof.stance, acc, "leg_profile.stance")

    def __getattr__(self, name: str) -> Any:
        return getattr(self._p, name)


if __name__ == "__main__":
    raise SystemExit(main())
