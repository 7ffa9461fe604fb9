"""Per-stage profile of the loop ``hlip cassie walk`` runs (:func:`hlip.sim.walk.run_walk` with the
CLI's progress callback), with the config's defaults (the InEKF on noisy sensors) or any estimator.

Every stage is wrapped with a timer (wall and thread CPU time, ``time.thread_time``: the CPU figure
does not count the time the process is preempted by other jobs on the shared machine):

* ``controller`` (``CassieController.step``), ``mj_step`` (``mujoco.mj_step`` inside the backend's
  step), ``observe`` (the backend's truth sample, ``MujocoBackend.observe``, mean per tick: the
  loop skips it for an estimator that reads the simulation itself), ``backend_rest`` (the torque
  clipping: ``MujocoBackend.advance`` minus ``mj_step``);
* ``estimator`` (``Estimator.update``, or ``sense`` where the loop calls it), of it
  ``est_kernel`` (the fused compiled tick, ``_run``: sensors, closed chain, momentum observer, the
  InEKF's update and propagation), ``est_switch`` (a contact switch: ``InEKF.update`` and
  ``_run_tail``, mean per tick), ``est_noise`` (a block of noise samples, mean per tick) and
  ``est_glue`` (the rest: Python around them, the observation);
* ``monitor`` (``EstimationMonitor.record``: the scores against the simulator), ``logging``
  (``WalkRecorder.tick``), ``progress`` (the CLI's stderr line, mean per tick), ``loop_rest`` (the
  mean tick minus the means of the stages above: the loop, its hooks, the fall checks, the timers);

and, per tick, the closed chain's Newton iterations. Medians per tick [us] (means where said) and
each stage's ratio to ``mj_step``'s median in the same run; then an uninstrumented ``run_walk`` of
the same configuration gives the real-time factor as ``--json`` reports it (``realtime_factor``,
wall) and in CPU time (``realtime_factor_cpu``: simulated time over the loop's thread CPU time).
The stages inside the compiled tick are timed by ``benchmarks/bench_estimation.py`` (the staged
path). Not pinned unless ``--pin`` (the CLI is not pinned); the 1-minute load average is printed.

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_walk_loop.py \
        [--gait g1|g2|g3|g4|cli] [--duration 10] [--estimator inekf|truth] [--sensors noisy|ideal] \
        [--repeats N] [--pin] [--json]

``--gait cli`` is ``hlip cassie walk --velocity 0.5 0`` (the defaults' gait, 0.5 m/s forward).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from typing import Any

import numpy as np

from bench_cassie import _timed  # the same timer (wall and thread CPU time), benchmarks/ on sys.path
from hlip.config import set_dotted
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.sim import backend as backend_module
from hlip.sim import walk as walk_module
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import cassie_fused
from hlip.sim.estimators.cassie_inekf import InekfEstimator
from hlip.sim.estimators.evaluation import EstimationMonitor
from hlip.sim.estimators.inekf import InEKF
from hlip.sim.estimators.truth import TruthEstimator
from hlip.sim.log import WalkRecorder
from hlip.sim.loop import warm_up
from hlip.sim.walk import WalkConfig, run_walk

GAITS: dict[str, tuple[str | None, str | None, tuple[float, float]]] = {
    "cli": (None, None, (0.5, 0.0)),
    "g1": ("p1", "p2", (0.2, 0.0)),
    "g2": ("p2", "p1", (0.0, 0.2)),
    "g3": ("p2", "p2", (-0.25, -0.25)),
    "g4": ("p1", "p1", (0.25, -0.15)),
}
STAGES = (
    "controller", "mj_step", "observe", "backend_step", "estimator", "est_kernel", "est_switch",
    "est_noise", "monitor", "logging", "progress", "loop",
)  # fmt: skip


SENSE = "sense" if hasattr(InekfEstimator, "sense") else "update"  # the InEKF's tick the loop calls


def walk_config(gait: str, duration: float, estimator: str, sensors: str) -> WalkConfig:
    """The walk of ``hlip cassie walk`` for ``gait`` with the estimator and sensor mode given."""
    sag, cor, vel = GAITS[gait]
    tree = WalkConfig(velocity=vel, duration=duration)
    if sag is not None and cor is not None:
        tree = dataclasses.replace(tree, sagittal=sag, coronal=cor)
    tree = set_dotted(tree, "estimator.name", estimator)
    return set_dotted(tree, "estimator.sensors.mode", sensors)


def _progress(t: float, rtf: float) -> None:  # the CLI's progress line
    sys.stderr.write(f"hlip cassie walk: t = {t:.1f} s, realtime factor {rtf:.2f}\n")
    sys.stderr.flush()


def profile(tree: WalkConfig) -> dict[str, Any]:
    """One instrumented ``run_walk`` of ``tree``: per-stage medians / means (wall and CPU) [us]."""
    # the backend's stepping method the loop calls: advance where the estimator senses by itself,
    # step otherwise (and on a tree without advance / sense: a baseline)
    sensing = hasattr(MujocoBackend, "advance") and SENSE == "sense" and tree.estimator.name == "inekf"
    STEP = "advance" if sensing else "step"
    wall: dict[str, list[float]] = {k: [] for k in STAGES}
    cpu: dict[str, list[float]] = {k: [] for k in STAGES}
    iters: list[int] = []
    fused_tick = cassie_fused.FusedTick.tick

    def counted_tick(self: Any, *args: Any) -> Any:
        out = fused_tick(self, *args)
        iters.append(self.est.chain.sol.iterations)
        return out

    rng_fill: list[Any] = []

    class _TimedRng:  # the noise block's draw, timed (the Generator's own method is read-only)
        def __init__(self, rng: Any) -> None:
            self.rng = rng

        def standard_normal(self, *a: Any, **k: Any) -> Any:
            return _timed(self.rng.standard_normal, wall["est_noise"], cpu["est_noise"])(*a, **k)

    init = cassie_fused.FusedTick.__init__

    def init_timed(self: Any, *args: Any) -> None:
        init(self, *args)
        if self._rng is not None:
            self._rng = _TimedRng(self._rng)
            rng_fill.append(self)

    update = InEKF.update
    patches: list[tuple[Any, str, Any]] = [
        (CassieController, "step", _timed(CassieController.step, wall["controller"], cpu["controller"])),
        (
            backend_module.mujoco,
            "mj_step",
            _timed(backend_module.mujoco.mj_step, wall["mj_step"], cpu["mj_step"]),
        ),
        (MujocoBackend, "observe", _timed(MujocoBackend.observe, wall["observe"], cpu["observe"])),
        # a tree without MujocoBackend.advance / InekfEstimator.sense (a baseline): step / update
        (
            MujocoBackend,
            STEP,
            _timed(getattr(MujocoBackend, STEP), wall["backend_step"], cpu["backend_step"]),
        ),
        (InekfEstimator, SENSE, _timed(getattr(InekfEstimator, SENSE), wall["estimator"], cpu["estimator"])),
        (TruthEstimator, "update", _timed(TruthEstimator.update, wall["estimator"], cpu["estimator"])),
        (cassie_fused, "_run", _timed(cassie_fused._run, wall["est_kernel"], cpu["est_kernel"])),
        (cassie_fused, "_run_tail", _timed(cassie_fused._run_tail, wall["est_switch"], cpu["est_switch"])),
        (InEKF, "update", _timed(update, wall["est_switch"], cpu["est_switch"])),
        (cassie_fused.FusedTick, "tick", counted_tick),
        (cassie_fused.FusedTick, "__init__", init_timed),
        (EstimationMonitor, "record", _timed(EstimationMonitor.record, wall["monitor"], cpu["monitor"])),
        (WalkRecorder, "tick", _timed(WalkRecorder.tick, wall["logging"], cpu["logging"])),
        (walk_module, "run_loop", _timed(walk_module.run_loop, wall["loop"], cpu["loop"])),
    ]
    saved = [(obj, attr, getattr(obj, attr)) for obj, attr, _ in patches]
    for obj, attr, fn in patches:
        setattr(obj, attr, fn)
    prog = _timed(_progress, wall["progress"], cpu["progress"])
    try:
        log = run_walk(tree, progress=prog)
    finally:
        for obj, attr, fn in saved:
            setattr(obj, attr, fn)
    n = log.t.size
    # the warm-up's ticks (run_walk's throwaway estimator) come first: keep the last n of each
    for d in (wall, cpu):
        for k in ("controller", "mj_step", "backend_step", "estimator", "est_kernel"):
            d[k] = d[k][-n:]
    out: dict[str, Any] = {"ticks": n, "wall_s": log.wall_s}
    for name, d in (("wall", wall), ("cpu", cpu)):
        total = d["loop"][-1]  # the timed loop itself
        med = {k: float(np.median(v) * 1e6) if v else 0.0 for k, v in d.items() if k != "loop"}
        mean = {k: float(np.sum(v) / n * 1e6) for k, v in d.items() if k != "loop"}
        bs = np.asarray(d["backend_step"])
        rest = bs - np.asarray(d["mj_step"])
        if STEP == "step":  # step includes the sample
            rest = rest - np.asarray(d["observe"][-n:])
        med["backend_rest"] = float(np.median(rest) * 1e6)
        for k in ("est_switch", "est_noise", "progress", "observe"):
            med[k] = mean[k]  # rare events: their mean per tick
        med["est_glue"] = mean["estimator"] - mean["est_kernel"] - mean["est_switch"] - mean["est_noise"]
        med["loop_rest"] = (
            total / n * 1e6
            - mean["controller"]
            - mean["backend_step"]
            - (mean["observe"] if STEP == "advance" else 0.0)
            - mean["estimator"]
            - mean["monitor"]
            - mean["logging"]
            - mean["progress"]
        )
        med["tick_mean"] = total / n * 1e6
        out[f"{name}_us"] = med
        out[f"{name}_ratio_to_mj_step"] = {k: v / med["mj_step"] for k, v in med.items()}
    it = np.asarray(iters[-n:]) if iters else np.zeros(0)
    out["newton_iterations"] = (
        {"mean": float(it.mean()), "max": int(it.max()), "hist": np.bincount(it).tolist()}
        if it.size
        else None
    )
    out["noise_blocks"] = len(wall["est_noise"])
    return out


def plain(tree: WalkConfig) -> dict[str, float]:
    """An uninstrumented ``run_walk`` as the CLI runs it: real-time factor (wall, CPU), final velocity."""
    cpu_loop: list[float] = []
    saved = walk_module.run_loop
    walk_module.run_loop = _timed(saved, [], cpu_loop)  # its CPU time (one timer around the loop)
    try:
        log = run_walk(tree, progress=_progress)
    finally:
        walk_module.run_loop = saved
    cpu = cpu_loop[-1]
    sim = float(log.t[-1] - log.t[0])
    v = log.final_velocity()
    return {
        "realtime_factor": sim / log.wall_s,
        "realtime_factor_cpu": sim / cpu,  # simulated time over the timed loop's thread CPU time
        "final_velocity_x": v[0],
        "final_velocity_y": v[1],
        "fell": float(log.fell()),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--gait", default="cli", choices=tuple(GAITS))
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--estimator", default="inekf", choices=("inekf", "truth"))
    p.add_argument("--sensors", default="noisy", choices=("noisy", "ideal"))
    p.add_argument("--repeats", type=int, default=1, help="plain runs after the profile")
    p.add_argument("--pin", action="store_true", help="pin to one core (the CLI is not pinned)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    if a.pin and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    tree = walk_config(a.gait, a.duration, a.estimator, a.sensors)
    warm_up(load_model(tree.robot.model))
    res = profile(tree)
    res["plain"] = [plain(tree) for _ in range(a.repeats)]
    res["load_average_1min"] = os.getloadavg()[0]
    res["config"] = {"gait": a.gait, "estimator": a.estimator, "sensors": a.sensors, "duration_s": a.duration}
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"load average (1 min): {res['load_average_1min']:.2f}; {res['ticks']} ticks")
    w, c = res["wall_us"], res["cpu_us"]
    wr, cr = res["wall_ratio_to_mj_step"], res["cpu_ratio_to_mj_step"]
    print(f"{'stage':14s} {'wall us':>9s} {'x mj_step':>9s} {'cpu us':>9s} {'x mj_step':>9s}")
    for k in w:
        print(f"{k:14s} {w[k]:9.1f} {wr[k]:9.2f} {c[k]:9.1f} {cr[k]:9.2f}")
    print(f"newton iterations: {res['newton_iterations']}")
    for r in res["plain"]:
        v = f"({r['final_velocity_x']:+.6f}, {r['final_velocity_y']:+.6f})"
        rtf = f"{r['realtime_factor']:.2f} (CPU {r['realtime_factor_cpu']:.2f})"
        print(f"plain run_walk: realtime_factor {rtf}, final velocity {v}, fell {bool(r['fell'])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
