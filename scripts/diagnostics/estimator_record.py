"""Record the estimator's per-tick outputs with the estimator in the loop, to compare two trees.

Gait 1 (sP1-cP2, 0.2 m/s commanded at ``--command-time``), ``--estimator inekf --sensors noisy``,
``hlip.sim.loop.run_loop``'s order; per tick one row: the observation (joints, velocities,
quaternion, gyro, pelvis velocity), the filter's position and covariance, the detector's loads and
contact flags, and the simulation's ``qpos``. Run it under each tree and compare the files
(docs/estimation.md, *Cost*: main 75b9b15 against the fused tick, 0.0 difference):

    PYTHONPATH=../main/src .venv/bin/python scripts/diagnostics/estimator_record.py /tmp/a.npy
    PYTHONPATH=src .venv/bin/python scripts/diagnostics/estimator_record.py /tmp/b.npy
    .venv/bin/python -c "import numpy as np; print(np.array_equal(np.load('/tmp/a.npy'),
        np.load('/tmp/b.npy')))"
"""

from __future__ import annotations

import argparse

import numpy as np

from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import SensorConfig
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import make_estimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.walk import WalkConfig, controller_config

__all__ = ["main"]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out", help="the .npy file to write")
    p.add_argument("--duration", type=float, default=3.0)
    p.add_argument("--command-time", type=float, default=1.5)
    a = p.parse_args()
    model = load_model()
    backend = MujocoBackend(model)
    walk = WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0), command_time=a.command_time)
    ctl = CassieController(model, controller_config(walk))
    est = make_estimator(EstimatorConfig(name="inekf", sensors=SensorConfig(mode="noisy")), backend)
    obs = est.reset(backend.reset())
    rows = []
    for _ in range(round(a.duration / backend.dt_s)):
        cmd, _ = ctl.step(obs)
        obs = est.update(backend.step(cmd.torques_nm))
        core = est.core  # type: ignore[attr-defined]
        parts = [
            obs.q_joints_rad, obs.qd_joints_rad_s, obs.quat_pelvis_wxyz, obs.omega_pelvis_in_pelvis_rad_s,
            obs.v_pelvis_in_world_m_s, core.filter.p, core.filter.P.ravel(), core.contact.load_n,
            core.contact.contact.astype(float), backend.data.qpos,
        ]  # fmt: skip
        rows.append(np.concatenate(parts))
    np.save(a.out, np.array(rows))
    print(f"{a.out}: {len(rows)} ticks")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
