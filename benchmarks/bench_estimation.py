"""Benchmark of Cassie's estimation stack (sensors, closed chain, contact detection, InEKF) against
MuJoCo's own step and the walking controller's tick, timed side by side in one run.

One closed-loop run of the truth-fed controller (stand 1 s, step in place, walk from 3.5 s) with the
estimator ticking alongside (:class:`hlip.sim.estimators.cassie_inekf.CassieEstimator`); every 0.5 ms tick
times each stage of the estimator (``tick_staged``'s stages, ``estimator_total`` their sum), the
estimator's tick as the loop runs it (``estimator_tick``: a twin estimator's ``tick``, fused with the
momentum detector, on the same samples), the controller's tick and ``mj_step``. Reports medians and p99 and
the load-independent ratios to ``mj_step`` (the machine is shared). Pinned to one core with
single-threaded BLAS (``--all-cores`` lifts the pin); the 1-minute load average is printed.

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_estimation.py \
        [--duration 5] [--sensors noisy|ideal] [--contact momentum|spring] [--json] [--all-cores] \
        [--closed-loop N]

``--closed-loop N`` adds the end-to-end figures: the truth estimator with ideal sensors and the InEKF
with noisy sensors in the loop, alternating N times in the same process: the median tick
(controller + estimator) and the real-time factor (simulated time over wall time, physics included).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from hlip.robots.cassie.chain_kernels import foot_covariances  # noqa: E402
from hlip.robots.cassie.contact import ContactConfig  # noqa: E402
from hlip.robots.cassie.controller import CassieController  # noqa: E402
from hlip.robots.cassie.model import load_model  # noqa: E402
from hlip.robots.cassie.sensors import SensorConfig  # noqa: E402
from hlip.sim.backend import MujocoBackend  # noqa: E402
from hlip.sim.estimators import make_estimator  # noqa: E402
from hlip.sim.estimators.cassie_inekf import CassieEstimator  # noqa: E402
from hlip.sim.estimators.config import EstimatorConfig  # noqa: E402
from hlip.sim.loop import warm_up  # noqa: E402
from hlip.sim.walk import WalkConfig, controller_config  # noqa: E402

STAGES = ("sensors", "closed_chain", "contact", "inekf_update", "inekf_propagate", "estimator_total")
# the estimator's tick as the loop runs it (CassieEstimator.tick: fused with the momentum detector)
FUSED = "estimator_tick"


def run(duration: float, sensors: str, contact: str = "momentum") -> dict[str, Any]:
    model = load_model()
    warm_up(model)
    backend = MujocoBackend(model)
    ctl = CassieController(
        model, controller_config(WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0)))
    )
    obs = backend.reset()
    d = backend.data
    mujoco.mj_forward(model, d)
    cfg = EstimatorConfig(
        sensors=SensorConfig(mode=sensors),  # type: ignore[arg-type]
        contact=ContactConfig(method=contact),  # type: ignore[arg-type]
    )
    est = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    fused = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())  # a twin on the same samples
    n = round(duration / backend.dt_s)
    t = {k: np.zeros(n) for k in (*STAGES, FUSED, "controller", "mj_step")}
    pc = time.perf_counter
    for i in range(n):
        t0 = pc()
        cmd, _ = ctl.step(obs)
        t1 = pc()
        mujoco.mj_step(model, d)
        t2 = pc()
        obs = backend.observe()
        # the estimator's tick, stage by stage (CassieEstimator.tick without the Observation copy)
        s0 = pc()
        f = est.sensors.read(d)
        s1 = pc()
        sol = est.chain.solve(f.q_measured_rad, f.qd_measured_rad_s)
        s2 = pc()
        flags = est.detect(f, sol, cmd.torques_nm)
        foot_covariances(sol.foot_jac_measured, f.var_measured_rad2, est._cov)
        s3 = pc()
        est.filter.update(flags, sol.foot_in_pelvis_m, est._cov)
        s4 = pc()
        est.filter.propagate(f.gyro_rad_s, f.accel_m_s2, est.dt_s)
        s5 = pc()
        for k, v in zip(STAGES, (s1 - s0, s2 - s1, s3 - s2, s4 - s3, s5 - s4, s5 - s0), strict=True):
            t[k][i] = v
        s6 = pc()
        fused.tick(d, cmd.torques_nm)
        t[FUSED][i] = pc() - s6
        t["controller"][i] = t1 - t0
        t["mj_step"][i] = t2 - t1
    skip = min(200, n // 10)
    med = {k: float(np.median(v[skip:]) * 1e6) for k, v in t.items()}
    p99 = {k: float(np.percentile(v[skip:], 99) * 1e6) for k, v in t.items()}
    return {
        "sensors_mode": sensors,
        "contact_method": contact,
        "duration_s": duration,
        "median_us": med,
        "p99_us": p99,
        "ratio_to_mj_step": {k: med[k] / med["mj_step"] for k in med},
        "tick_with_estimator_median_us": med["controller"] + med[FUSED],
        "load_average_1min": os.getloadavg()[0],
    }


def closed_loop(duration: float, estimator: str, sensors: str, contact: str = "momentum") -> dict[str, float]:
    """The estimator in the loop (``hlip.sim.loop.run_loop``'s order: controller, ``mj_step``,
    estimator), gait 1 from rest: median tick (controller + estimator, the physics step apart) [us]
    and the real-time factor (simulated over wall time, physics included)."""
    model = load_model()
    warm_up(model)
    backend = MujocoBackend(model)
    ctl = CassieController(
        model, controller_config(WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0)))
    )
    cfg = EstimatorConfig(
        name=estimator,  # type: ignore[arg-type]
        sensors=SensorConfig(mode=sensors),  # type: ignore[arg-type]
        contact=ContactConfig(method=contact),  # type: ignore[arg-type]
    )
    est = make_estimator(cfg, backend)
    obs = est.reset(backend.reset())
    n = round(duration / backend.dt_s)
    tick = np.zeros(n)
    pc = time.perf_counter
    w0 = pc()
    for i in range(n):
        t0 = pc()
        cmd, _ = ctl.step(obs)
        t1 = pc()
        sample = backend.step(cmd.torques_nm)
        t2 = pc()
        obs = est.update(sample)
        tick[i] = (t1 - t0) + (pc() - t2)
    wall = pc() - w0
    skip = min(200, n // 10)
    return {
        "tick_median_us": float(np.median(tick[skip:]) * 1e6),
        "tick_p99_us": float(np.percentile(tick[skip:], 99) * 1e6),
        "real_time_factor": duration / wall,
    }


def side_by_side(duration: float, repeats: int, contact: str = "momentum") -> dict[str, Any]:
    """``truth``/``ideal`` and ``inekf``/``noisy`` in the loop, alternating ``repeats`` times in one
    process (same machine state for both); per kind the runs' figures and their medians."""
    runs: dict[str, list[dict[str, float]]] = {"truth_ideal": [], "inekf_noisy": []}
    for _ in range(repeats):
        runs["truth_ideal"].append(closed_loop(duration, "truth", "ideal", contact))
        runs["inekf_noisy"].append(closed_loop(duration, "inekf", "noisy", contact))
    med = {k: {f: float(np.median([r[f] for r in v])) for f in v[0]} for k, v in runs.items()}
    return {"duration_s": duration, "runs": runs, "median": med, "load_average_1min": os.getloadavg()[0]}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--duration", type=float, default=5.0)
    p.add_argument("--sensors", default="noisy", choices=("ideal", "noisy"))
    p.add_argument("--contact", default="momentum", choices=("momentum", "spring"))
    p.add_argument("--json", action="store_true")
    p.add_argument("--all-cores", action="store_true")
    p.add_argument(
        "--closed-loop",
        type=int,
        default=0,
        metavar="N",
        help="also run truth/ideal and inekf/noisy in the loop, alternating N times (tick, real-time factor)",
    )
    a = p.parse_args()
    if not a.all_cores and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    res = run(a.duration, a.sensors, a.contact)
    if a.closed_loop > 0:
        res["closed_loop"] = side_by_side(a.duration, a.closed_loop, a.contact)
    if a.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"load average (1 min): {res['load_average_1min']:.2f}", file=sys.stderr)
        for k in res["median_us"]:
            m, q, r = res["median_us"][k], res["p99_us"][k], res["ratio_to_mj_step"][k]
            print(f"{k:18s} median {m:8.1f} us  p99 {q:8.1f} us  x mj_step {r:5.2f}")
        print(f"controller + estimator median: {res['tick_with_estimator_median_us']:.1f} us")
        if "closed_loop" in res:
            for kind, runs in res["closed_loop"]["runs"].items():
                for r in runs:
                    print(
                        f"in the loop, {kind:12s}: tick median {r['tick_median_us']:6.1f} us  "
                        f"p99 {r['tick_p99_us']:7.1f} us  real-time factor {r['real_time_factor']:.2f}"
                    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
