"""Per-tick counts of the estimator (issue 10, *Cost* in docs/estimation.md): compiled-kernel
dispatches and MuJoCo binding calls made from Python, and numba (NRT) allocations, for the
stage-by-stage tick (``CassieEstimator.tick_staged``, main's path) and the fused tick (``tick``).

Gait 1 (sP1-cP2, 0.2 m/s), noisy sensors, the controller on truth: 4 s to reach walking, then
``--ticks`` ticks counted, only inside the estimator's call. Dispatches are counted by wrapping every
numba dispatcher of the estimator's modules and the MuJoCo functions it calls (a call from compiled
code to compiled code, or to MuJoCo's C function, is not a Python call and is not counted). NRT
allocations need numba's statistics, switched on by the environment (this script sets it before
importing numba); they include the array arguments numba converts at each dispatch.

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python scripts/diagnostics/estimator_counts.py [--ticks 400]
"""

from __future__ import annotations

import argparse
import collections
import importlib
import json
import os
from collections.abc import Callable
from typing import Any

os.environ["NUMBA_NRT_STATS"] = "1"

import mujoco
from numba.core.registry import CPUDispatcher
from numba.core.runtime import rtsys

from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import SensorConfig
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import CassieEstimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.loop import warm_up
from hlip.sim.walk import WalkConfig, controller_config

__all__ = ["main"]

MODULES = (
    "hlip.robots.cassie.sensors",
    "hlip.robots.cassie.closed_chain",
    "hlip.robots.cassie.chain_kernels",
    "hlip.robots.cassie.contact_momentum",
    "hlip.sim.estimators.cassie_inekf",
    "hlip.sim.estimators.cassie_fused",
    "hlip.sim.estimators.inekf",
    "hlip.sim.estimators.inekf_kernels",
)
MUJOCO_CALLS = (
    "mj_kinematics", "mj_comPos", "mj_crb", "mj_comVel", "mj_passive", "mj_rne", "mj_mulM", "mj_jac",
    "mju_mat2Quat",
)  # fmt: skip


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ticks", type=int, default=400)
    a = p.parse_args()
    model = load_model()
    warm_up(model)
    backend = MujocoBackend(model)
    ctl = CassieController(
        model, controller_config(WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0)))
    )
    obs = backend.reset()
    d = backend.data
    mujoco.mj_forward(model, d)
    cfg = EstimatorConfig(sensors=SensorConfig(mode="noisy"))
    fused = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    staged = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    gear = model.actuator_gear[:, 0]
    for _ in range(round(4.0 / backend.dt_s)):
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
        fused.tick(d, d.ctrl * gear)
        staged.tick_staged(d, d.ctrl * gear)
    counts: collections.Counter[str] = collections.Counter()

    def counting(fn: Callable[..., Any], kind: str) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            counts[kind] += 1
            return fn(*args, **kwargs)

        return wrapper

    for name in MODULES:
        mod = importlib.import_module(name)
        for attr, obj in list(vars(mod).items()):
            if isinstance(obj, CPUDispatcher):
                setattr(mod, attr, counting(obj, "dispatches"))
    for attr in MUJOCO_CALLS:
        setattr(mujoco, attr, counting(getattr(mujoco, attr), "mujoco_calls"))
    per: dict[str, dict[str, float]] = {}
    for label in ("staged", "fused"):
        total: collections.Counter[str] = collections.Counter()
        measured, other = (
            (staged.tick_staged, fused.tick) if label == "staged" else (fused.tick, staged.tick_staged)
        )
        for _ in range(a.ticks):
            cmd, _ = ctl.step(obs)
            obs = backend.step(cmd.torques_nm)
            tau = d.ctrl * gear
            counts.clear()
            n0 = rtsys.get_allocation_stats().alloc
            measured(d, tau)
            total["nrt_allocations"] += rtsys.get_allocation_stats().alloc - n0
            total.update(counts)
            other(d, tau)  # both estimators tick every sample; only one is counted
        per[label] = {k: v / a.ticks for k, v in total.items()}
    print(json.dumps(per, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
