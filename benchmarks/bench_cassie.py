"""Benchmark of the Cassie CLF-QP controller against MuJoCo's own step, timed side by side.

One closed-loop run (stand 1 s, then stepping in place, optionally walking): every 0.5 ms tick times
the controller (``WalkingController.step``: one ``mj_forward`` on the controller's MjData, outputs,
QP build, ProxQP solve) and the simulator's ``mj_step`` of the same tick. Reports the median and p99
of both, their ratio, and the closed-loop real-time factor (simulated time / wall time of the whole
loop). The ratio tick / mj_step is the load-independent number (the machine is shared).

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_cassie.py [--duration 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import mujoco
import numpy as np

from hlip.cassie import load_model
from hlip.cassie.backend import MujocoBackend
from hlip.cassie.controller import ControllerConfig, Domain, WalkingController


def run(duration_s: float, velocity: tuple[float, float]) -> dict[str, Any]:
    model = load_model()
    backend = MujocoBackend(model)
    ctl = WalkingController(model, ControllerConfig(velocity=velocity, command_time_s=2.0))
    obs = backend.reset()
    d = backend.data
    gear = model.actuator_gear[:, 0]
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    n = round(duration_s / backend.dt_s)
    tick = np.zeros(n)
    step = np.zeros(n)
    dom = np.zeros(n, np.int8)
    wall0 = time.perf_counter()
    for i in range(n):
        t0 = time.perf_counter()
        cmd, info = ctl.step(obs)
        t1 = time.perf_counter()
        np.clip(cmd.torques_nm / gear, lo, hi, out=d.ctrl)
        mujoco.mj_step(model, d)
        t2 = time.perf_counter()
        obs = backend.observe()
        tick[i], step[i], dom[i] = t1 - t0, t2 - t1, info.domain
    wall = time.perf_counter() - wall0
    walking = dom != Domain.STAND

    def stats(a: np.ndarray) -> dict[str, float]:
        return {"median_us": float(np.median(a) * 1e6), "p99_us": float(np.percentile(a, 99) * 1e6)}

    return {
        "ticks": n,
        "controller": stats(tick),
        "controller_walking": stats(tick[walking]) if walking.any() else None,
        "mj_step": stats(step),
        "ratio_median_tick_over_mj_step": float(np.median(tick) / np.median(step)),
        "realtime_factor": float(n * backend.dt_s / wall),
        "budget_us": backend.dt_s * 1e6,
        "pelvis_height_min_m": float(d.qpos[2]),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=3.0, help="simulated seconds (default 3)")
    p.add_argument("--velocity", type=float, nargs=2, default=(0.0, 0.0), metavar=("VX", "VY"))
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    r = run(a.duration, tuple(a.velocity))
    if a.json:
        json.dump(r, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        c, s = r["controller"], r["mj_step"]
        print(f"controller tick: median {c['median_us']:.0f} us, p99 {c['p99_us']:.0f} us")
        print(f"mj_step:         median {s['median_us']:.1f} us, p99 {s['p99_us']:.1f} us")
        print(f"ratio tick / mj_step (median): {r['ratio_median_tick_over_mj_step']:.1f}")
        print(
            f"closed-loop real-time factor: {r['realtime_factor']:.2f} (budget {r['budget_us']:.0f} us/tick)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
