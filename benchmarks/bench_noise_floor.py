"""The machine's own tail: fixed work units timed as the controller's tick is, between ``mj_step`` s.

Issue 12's p99 target compares the tick's 99th percentile with ``mj_step``'s median. On a shared
or virtual machine part of any 30-40 us piece of work's p99 is the machine's (the host preempting
the guest, other jobs evicting the caches), not the work's. This script measures that floor in the
same sitting: a compiled unit of **fixed** arithmetic on a small, cache-resident array (the same
operations every call), calibrated to each duration asked for (default 10, 20, 30, 40 us), run as
many times as a bench_cassie.py run has ticks, each call between two ``mj_step`` calls of a
standing Cassie (the loop's pattern) and timed by ``perf_counter`` / ``thread_time`` around the
Python call, as ``bench_cassie.py`` times the tick. Printed per unit: median, p90, p99 and p99
over its median: a tick of that median has at least that tail on this machine whatever its own
work. Divide the p99 by the ``mj_step`` median of a ``bench_cassie.py`` run of the same sitting
for the target's ratio (the ``mj_step`` timed here is a passive Cassie falling from its initial
state, there only for the loop's memory traffic: ``mj_step_passive``).

    python benchmarks/bench_noise_floor.py [--ticks 10000] [--work-us 10 20 30 40] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import mujoco
import numpy as np
from numba import njit

from hlip.robots.cassie import load_model


@njit(cache=True)
def _unit(a: np.ndarray, reps: int) -> float:  # pragma: no cover (compiled)
    """``reps`` passes of a multiply-add over ``a`` (256 floats, 2 KiB: in L1): fixed work."""
    s = 0.0
    n = a.size
    for k in range(reps):
        for i in range(n):
            s += a[i] * a[(i + k) & (n - 1)]
    return s


def _calibrate(a: np.ndarray, target_us: float) -> int:
    """Passes of :func:`_unit` whose median call lasts about ``target_us`` [us] (hot)."""

    def median_us(reps: int) -> float:
        t = []
        for _ in range(200):
            t0 = time.perf_counter()
            _unit(a, reps)
            t.append(time.perf_counter() - t0)
        return float(np.median(t)) * 1e6

    reps = 8
    for _ in range(3):
        reps = max(1, round(reps * target_us / max(median_us(reps), 1e-3)))
    return reps


def run(ticks: int, work_us: list[float]) -> dict[str, Any]:
    """The floor figures (see the module docstring); times in [us]."""
    model = load_model()
    data = mujoco.MjData(model)
    a = np.linspace(0.0, 1.0, 256)
    _unit(a, 1)
    mj = np.empty(ticks)
    for i in range(ticks):  # (a passive model: not the controlled walk's mj_step)
        if i % 2000 == 0:
            mujoco.mj_resetData(model, data)
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        mj[i] = time.perf_counter() - t0
    mj_med = float(np.median(mj)) * 1e6
    units = []
    for target in work_us:
        reps = _calibrate(a, target)
        wall, cpu = np.empty(ticks), np.empty(ticks)
        mujoco.mj_resetData(model, data)
        for i in range(ticks):
            if i % 2000 == 0:
                mujoco.mj_resetData(model, data)
            mujoco.mj_step(model, data)
            c0, t0 = time.thread_time(), time.perf_counter()
            _unit(a, reps)
            wall[i], cpu[i] = time.perf_counter() - t0, time.thread_time() - c0
        w = wall * 1e6
        med, p90, p99 = (float(x) for x in np.percentile(w, [50, 90, 99]))
        units.append(
            {
                "target_us": target,
                "passes": reps,
                "median_us": med,
                "p90_us": p90,
                "p99_us": p99,
                "p99_cpu_us": float(np.percentile(cpu * 1e6, 99)),
                "p99_over_median": p99 / med,
            }
        )
    return {
        "ticks": ticks,
        "mj_step_passive": {"median_us": mj_med, "p99_us": float(np.percentile(mj, 99)) * 1e6},
        "units": units,
        "load_average_1min": os.getloadavg()[0],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ticks", type=int, default=10000, help="calls per unit (default 10000)")
    p.add_argument("--work-us", type=float, nargs="+", default=[10.0, 20.0, 30.0, 40.0])
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    r = run(a.ticks, list(a.work_us))
    if a.json:
        print(json.dumps(r, indent=2))
        return 0
    so = r["mj_step_passive"]
    print(f"mj_step (passive model): median {so['median_us']:.1f} us, p99 {so['p99_us']:.1f} us")
    for u in r["units"]:
        print(
            f"fixed unit {u['median_us']:5.1f} us: p90 {u['p90_us']:5.1f}, p99 {u['p99_us']:5.1f} "
            f"({u['p99_over_median']:.2f}x its median)"
        )
    print(f"load average (1 min): {r['load_average_1min']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
