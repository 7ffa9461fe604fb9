"""Benchmark of the Cassie CLF-QP controller against MuJoCo's own step, timed side by side.

One closed-loop run on the shared loop (:func:`hlip.sim.loop.run_loop`; stand 1 s, then stepping in
place, optionally walking): every 0.5 ms tick times the controller (``CassieController.step``: the
controller's own model evaluation, outputs, targets, QP build in compiled kernels, the QP solve by
``--solver``, the compiled active set by default) and the backend's step of the same tick (``mj_step``
plus the sensor copy), and ``mj_step`` alone (``mj_step_only``: a timer around ``mujoco.mj_step``).
Reports the median and p99 of both, their ratio, and the closed-loop real-time factor (simulated time /
wall time of the whole loop). The ratio tick / mj_step is the load-independent number (the machine is
shared). The process is pinned to one core with single-threaded BLAS (``--all-cores`` lifts the pin),
and the 1-minute load average is printed with the figures. ``--stages`` adds the median per stage of the
tick (kinematics, outputs + targets, contact and loop rows, QP build, QP solve, or the two as one
compiled call ``qp_build_solve`` where the tree has ``hlip.wbc.qp.build_and_solve``; with the fused
tick, the default where the tree has ``robots/cassie/tick_kernels.py``, ``fused_tick`` (all after the
domain machine), ``targets_python`` (its planner / profile part) and ``fused_call`` (the one compiled
call), the per-kernel stages then timing only the set-up ticks; each wrapped with a timer, which
adds about 1 us per stage).

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_cassie.py \
        [--duration 3] [--velocity VX VY] [--json] [--stages] [--all-cores]
        [--solver active-set|proxqp|osqp|daqp]
        [--qp tracking|clf]

``--gaits`` profiles the loop as ``hlip cassie walk`` runs it (:func:`hlip.sim.walk.run_walk`: logging
every tick, no stage timers inside the controller) on the four seed gaits (10 s, command at 3.5 s;
``--duration`` shortens them): per tick the median of the controller, ``mj_step``, the observation
(sensor copy), the rest of the backend step (torque clipping), the estimator, the logging
(``WalkRecorder.tick``) and what is left of the loop (hooks, fall checks), then the real-time factor
of an uninstrumented ``run_walk`` of the same gait (what ``--json`` reports as ``realtime_factor``).

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_cassie.py --gaits [--duration 10]

``benchmarks/bench_before_after.py`` runs this benchmark alternately on a baseline checkout and on
this tree (and with each solver) and prints the side-by-side table.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any

# one core: single-threaded BLAS / numba (set before numpy loads them); the process is pinned in main()
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from hlip.config import set_dotted  # noqa: E402
from hlip.domain import Domain  # noqa: E402
from hlip.robots.cassie import controller as controller_module  # noqa: E402
from hlip.robots.cassie import load_model  # noqa: E402
from hlip.robots.cassie.controller import CassieController  # noqa: E402
from hlip.robots.cassie.kinematics import KinematicState  # noqa: E402
from hlip.sim import backend as backend_module  # noqa: E402
from hlip.sim.backend import MujocoBackend  # noqa: E402
from hlip.sim.estimators import TruthEstimator  # noqa: E402
from hlip.sim.estimators.truth import TruthEstimator as _Truth  # noqa: E402
from hlip.sim.log import WalkRecorder  # noqa: E402
from hlip.sim.loop import LoopHooks, run_loop, warm_up  # noqa: E402
from hlip.sim.walk import WalkConfig, controller_config, run_walk  # noqa: E402

# the four seed gaits: (sagittal, coronal, velocity)
SEED_GAITS: dict[str, tuple[str, str, tuple[float, float]]] = {
    "g1": ("p1", "p2", (0.2, 0.0)),
    "g2": ("p2", "p1", (0.0, 0.2)),
    "g3": ("p2", "p2", (-0.25, -0.25)),
    "g4": ("p1", "p1", (0.25, -0.15)),
}


def _timed(fn: Callable[..., Any], sink: list[float], cpu: list[float] | None = None) -> Callable[..., Any]:
    """``fn`` with its wall time appended to ``sink`` (and its thread CPU time to ``cpu``)."""
    if cpu is None:

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            sink.append(time.perf_counter() - t0)
            return out

        return wrapper

    def wrapper_cpu(*args: Any, **kwargs: Any) -> Any:
        c0, t0 = time.thread_time(), time.perf_counter()
        out = fn(*args, **kwargs)
        t1, c1 = time.perf_counter(), time.thread_time()
        sink.append(t1 - t0)
        cpu.append(c1 - c0)
        return out

    return wrapper_cpu


def _instrument(ctl: CassieController) -> tuple[dict[str, list[float]], Callable[[], None]]:
    """Wrap the tick's stages with timers; returns the samples and an undo function."""
    stages: dict[str, list[float]] = {
        k: []
        for k in (
            "kinematics", "outputs", "targets", "contact_rows", "loop_rows", "qp_build", "qp_solve",
            "qp_build_solve", "fused_tick", "targets_python", "fused_call",
        )
    }  # fmt: skip
    # a tree with hlip.wbc.qp.build_and_solve (one compiled call with the active set) times it
    # as qp_build_solve, around build_qp and solver.solve when it falls back to them
    names = ("ssp_outputs", "dsp_outputs", "build_qp", "build_and_solve")
    saved = {name: getattr(controller_module, name) for name in names if hasattr(controller_module, name)}
    loop_rows = KinematicState.loop_rows
    wrap: list[tuple[object, str, str]] = [
        (ctl.kin, "update", "kinematics"),
        (controller_module, "ssp_outputs", "outputs"),
        (controller_module, "dsp_outputs", "outputs"),
        (controller_module, "build_qp", "qp_build"),
        (controller_module, "build_and_solve", "qp_build_solve"),
        (ctl, "_ssp_targets", "targets"),
        (ctl, "_dsp_targets", "targets"),
        (ctl, "_contact_rows", "contact_rows"),
        (KinematicState, "loop_rows", "loop_rows"),
        (ctl.solver, "solve", "qp_solve"),
        # the fused tick (trees with robots/cassie/tick_kernels.py): the part after the domain
        # machine, the targets' Python in it and its one compiled call
        (ctl, "_fused_tick", "fused_tick"),
        (ctl, "_ssp_setup", "targets_python"),
        (ctl, "_dsp_setup", "targets_python"),
    ]
    tk = getattr(controller_module, "tick_kernels", None)
    tick_saved = {name: getattr(tk, name) for name in ("ssp_tick", "dsp_tick")} if tk is not None else {}
    for name, fn in tick_saved.items():
        setattr(tk, name, _timed(fn, stages["fused_call"]))
    for obj, attr, stage in wrap:
        if hasattr(obj, attr):
            setattr(obj, attr, _timed(getattr(obj, attr), stages[stage]))

    def undo() -> None:
        for name, fn in saved.items():
            setattr(controller_module, name, fn)
        for name, fn in tick_saved.items():
            setattr(tk, name, fn)
        setattr(KinematicState, "loop_rows", loop_rows)  # noqa: B010 (mypy: no method assignment)

    return stages, undo


class _TimedController:
    """The controller with its ``step`` timed from outside (call and return included): wall time
    and the thread's CPU time (``time.thread_time``: not counting the time the process is preempted,
    which on a loaded machine dominates the wall-time tail)."""

    def __init__(self, ctl: CassieController) -> None:
        self.ctl, self.last_s, self.last_cpu_s = ctl, 0.0, 0.0

    def step(self, obs: Any) -> tuple[Any, Any]:
        c0, t0 = time.thread_time(), time.perf_counter()
        out = self.ctl.step(obs)
        t1, c1 = time.perf_counter(), time.thread_time()
        self.last_s, self.last_cpu_s = t1 - t0, c1 - c0
        return out


def run(
    duration_s: float,
    velocity: tuple[float, float],
    stages: bool = False,
    solver: str | None = None,
    qp: str = "tracking",
    eliminate_contacts: bool = False,
) -> dict[str, Any]:
    model = load_model()
    warm_up(model)  # numba: compile or load the kernels before timing
    backend = MujocoBackend(model)
    # the walking controller as `hlip cassie walk` runs it (defaults: sP2-cP2, aSLIP leg lengths)
    tree = set_dotted(WalkConfig(velocity=velocity, command_time=2.0), "wbc.weights.formulation", qp)
    if solver is not None:
        tree = set_dotted(tree, "wbc.solver.name", solver)
    if eliminate_contacts:
        tree = set_dotted(tree, "wbc.solver.eliminate_contacts", True)
    ctl = CassieController(model, controller_config(tree))
    samples, undo = _instrument(ctl) if stages else ({}, lambda: None)
    n = round(duration_s / backend.dt_s)
    tick = np.zeros(n)
    tick_cpu = np.zeros(n)
    step = np.zeros(n)
    dom = np.zeros(n, np.int8)
    mark = [0.0]
    timed = _TimedController(ctl)

    def on_tick(i: int, obs: Any, cmd: Any, info: Any) -> None:
        tick[i], tick_cpu[i], dom[i] = timed.last_s, timed.last_cpu_s, info.domain
        mark[0] = time.perf_counter()

    def after_step(i: int, obs: Any) -> bool:
        step[i] = time.perf_counter() - mark[0]
        return False

    # MuJoCo's own step alone as well (the denominator): a timer around mujoco.mj_step
    physics: list[float] = []
    physics_cpu: list[float] = []
    mj_step = backend_module.mujoco.mj_step
    backend_module.mujoco.mj_step = _timed(mj_step, physics, physics_cpu)
    wall0 = time.perf_counter()
    try:
        run_loop(backend, TruthEstimator(), timed, n, LoopHooks(on_tick, after_step))
    finally:
        backend_module.mujoco.mj_step = mj_step
    d = backend.data
    wall = time.perf_counter() - wall0
    undo()
    walking = dom != Domain.STAND

    def stats(a: np.ndarray) -> dict[str, float]:
        return {"median_us": float(np.median(a) * 1e6), "p99_us": float(np.percentile(a, 99) * 1e6)}

    return {
        "ticks": n,
        "controller": stats(tick),
        "controller_walking": stats(tick[walking]) if walking.any() else None,
        "mj_step": stats(step),
        "ratio_median_tick_over_mj_step": float(np.median(tick) / np.median(step)),
        # mj_step alone (without the observation copy and the torque clipping of the backend step)
        "mj_step_only": stats(np.asarray(physics[-n:])),
        "ratio_median_tick_over_mj_step_only": float(np.median(tick) / np.median(physics[-n:])),
        "ratio_p99_tick_over_mj_step_only": float(np.percentile(tick, 99) / np.median(physics[-n:])),
        "realtime_factor": float(n * backend.dt_s / wall),
        # the same two in thread CPU time (robust to preemption by other jobs on a shared machine)
        "controller_cpu": stats(tick_cpu),
        "mj_step_only_cpu": stats(np.asarray(physics_cpu[-n:])),
        "ratio_median_tick_over_mj_step_only_cpu": float(np.median(tick_cpu) / np.median(physics_cpu[-n:])),
        "ratio_p99_tick_over_mj_step_only_cpu": float(
            np.percentile(tick_cpu, 99) / np.median(physics_cpu[-n:])
        ),
        # the tail against the simulator's own tail (same run, CPU): on a shared machine both tails
        # are the machine's (preemption, cache and SMT sibling contention), not the tick's work
        "ratio_p99_tick_over_p99_mj_step_only_cpu": float(
            np.percentile(tick_cpu, 99) / np.percentile(physics_cpu[-n:], 99)
        ),
        "budget_us": backend.dt_s * 1e6,
        "pelvis_height_min_m": float(d.qpos[2]),
        # per-stage medians [us] (targets include the outputs; the walking ticks' second half)
        "stages_median_us": {k: float(np.median(v[len(v) // 2 :]) * 1e6) for k, v in samples.items() if v},
    }


def _median_us(a: list[float]) -> float:
    return float(np.median(a) * 1e6) if a else 0.0


def profile_gait(gait: str, duration_s: float, solver: str | None = None) -> dict[str, Any]:
    """Per-tick stage medians [us] of ``run_walk`` on a seed gait (class-level timers), then the
    real-time factor of an uninstrumented ``run_walk`` of the same gait."""
    sag, cor, vel = SEED_GAITS[gait]
    tree = WalkConfig(sagittal=sag, coronal=cor, velocity=vel, duration=duration_s)
    if solver is not None:
        tree = set_dotted(tree, "wbc.solver.name", solver)
    samples: dict[str, list[float]] = {
        k: [] for k in ("controller", "mj_step", "observe", "backend_step", "estimator", "logging")
    }
    mj_step = backend_module.mujoco.mj_step
    patches: list[tuple[Any, str, Any]] = [
        (CassieController, "step", "controller"),
        (backend_module.mujoco, "mj_step", "mj_step"),
        (MujocoBackend, "observe", "observe"),
        (MujocoBackend, "step", "backend_step"),
        (_Truth, "update", "estimator"),
        (WalkRecorder, "tick", "logging"),
    ]
    saved = [(obj, attr, getattr(obj, attr)) for obj, attr, _ in patches]
    for obj, attr, stage in patches:
        setattr(obj, attr, _timed(getattr(obj, attr), samples[stage]))
    try:
        log = run_walk(tree)
    finally:
        for obj, attr, fn in saved:
            setattr(obj, attr, fn)
    assert backend_module.mujoco.mj_step is mj_step
    n = len(samples["controller"])
    per_tick = log.wall_s / n
    med = {k: _median_us(v) for k, v in samples.items()}
    # backend_step includes mj_step and observe; the loop's rest is the mean tick minus the means
    mean = {k: float(np.sum(v) / n) for k, v in samples.items()}
    bs = samples["backend_step"]  # observe also ran once at reset: align on the steps
    med["backend_step"] = float(
        np.median(
            np.subtract(bs, np.add(samples["mj_step"][-len(bs) :], samples["observe"][-len(bs) :])) * 1e6
        )
    )
    med["loop_rest_mean"] = (
        per_tick - mean["controller"] - mean["backend_step"] - mean["estimator"] - mean["logging"]
    ) * 1e6
    plain = run_walk(tree)
    return {
        "gait": gait,
        "ticks": n,
        "stages_median_us": med,
        "controller_p99_us": float(np.percentile(samples["controller"], 99) * 1e6),
        "ratio_median_tick_over_mj_step": med["controller"] / med["mj_step"],
        "realtime_factor_instrumented": float(log.t[-1] / log.wall_s) if log.wall_s > 0 else 0.0,
        "realtime_factor": float(plain.t[-1] / plain.wall_s) if plain.wall_s > 0 else 0.0,
        "final_velocity": [float(x) for x in plain.final_velocity()],
        "fell": plain.fall_time_s is not None,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=3.0, help="simulated seconds (default 3)")
    p.add_argument("--velocity", type=float, nargs=2, default=(0.0, 0.0), metavar=("VX", "VY"))
    p.add_argument("--json", action="store_true")
    p.add_argument("--stages", action="store_true", help="also time the stages of the tick")
    p.add_argument(
        "--solver",
        choices=("active-set", "proxqp", "osqp", "daqp"),
        default=None,
        help="QP solver (wbc.solver.name; default: the config's, active-set)",
    )
    p.add_argument(
        "--eliminate-contacts",
        action="store_true",
        help="the active set with wbc.solver.eliminate_contacts (the contact equalities solved out first)",
    )
    p.add_argument(
        "--qp", choices=("tracking", "clf"), default="tracking", help="QP cost (wbc.weights.formulation)"
    )
    p.add_argument(
        "--all-cores", action="store_true", help="do not pin the process to one core (default: pinned)"
    )
    p.add_argument("--gaits", action="store_true", help="profile the walk CLI's loop on the four seed gaits")
    a = p.parse_args(argv)
    if not a.all_cores and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    if a.gaits:
        duration = a.duration if "--duration" in (argv or sys.argv) else 10.0
        warm_up(load_model())
        rows = [profile_gait(g, duration, a.solver) for g in SEED_GAITS]
        if a.json:
            json.dump({"gaits": rows, "load_average_1min": os.getloadavg()[0]}, sys.stdout, indent=2)
            sys.stdout.write("\n")
            return 0
        keys = list(rows[0]["stages_median_us"])
        print("gait  " + " ".join(f"{k:>14s}" for k in keys) + "  ratio   RTF(instr)  RTF  final v")
        for r in rows:
            s = r["stages_median_us"]
            v = r["final_velocity"]
            print(
                f"{r['gait']:5s} "
                + " ".join(f"{s[k]:14.1f}" for k in keys)
                + f"  {r['ratio_median_tick_over_mj_step']:5.2f}  {r['realtime_factor_instrumented']:9.2f}"
                + f"  {r['realtime_factor']:5.2f}  ({v[0]:+.5f}, {v[1]:+.5f}) fell={r['fell']}"
            )
        print(f"load average (1 min): {os.getloadavg()[0]:.2f}")
        return 0
    r = run(
        a.duration, tuple(a.velocity), stages=a.stages, solver=a.solver, qp=a.qp,
        eliminate_contacts=a.eliminate_contacts,
    )  # fmt: skip
    r["eliminate_contacts"] = a.eliminate_contacts
    r["solver"] = a.solver or WalkConfig().wbc.solver.name
    r["qp"] = a.qp
    r["cores"] = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    r["load_average_1min"] = os.getloadavg()[0]
    if a.json:
        json.dump(r, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        c, s = r["controller"], r["mj_step"]
        print(f"controller tick: median {c['median_us']:.0f} us, p99 {c['p99_us']:.0f} us")
        print(f"mj_step:         median {s['median_us']:.1f} us, p99 {s['p99_us']:.1f} us")
        print(f"ratio tick / mj_step (median): {r['ratio_median_tick_over_mj_step']:.1f}")
        so = r["mj_step_only"]
        print(
            f"mj_step alone:   median {so['median_us']:.1f} us; ratio tick / mj_step alone: median "
            f"{r['ratio_median_tick_over_mj_step_only']:.2f}, p99 {r['ratio_p99_tick_over_mj_step_only']:.2f}"
        )
        cc, sc = r["controller_cpu"], r["mj_step_only_cpu"]
        print(
            f"CPU time: tick median {cc['median_us']:.0f} us, p99 {cc['p99_us']:.0f} us; mj_step alone "
            f"median {sc['median_us']:.1f} us; ratio median "
            f"{r['ratio_median_tick_over_mj_step_only_cpu']:.2f}, "
            f"p99 {r['ratio_p99_tick_over_mj_step_only_cpu']:.2f} (over mj_step's own p99: "
            f"{r['ratio_p99_tick_over_p99_mj_step_only_cpu']:.2f})"
        )
        print(
            f"closed-loop real-time factor: {r['realtime_factor']:.2f} (budget {r['budget_us']:.0f} us/tick)"
        )
        print(f"cores used: {r['cores']}, load average (1 min) at the end: {r['load_average_1min']:.2f}")
        for k, v in r["stages_median_us"].items():
            print(f"  stage {k:13s} median {v:6.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
