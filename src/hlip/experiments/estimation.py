"""Open-loop evaluation of Cassie's state estimation: the walking controller runs on simulator truth
(as ``hlip cassie walk`` does today) while the sensors, the closed-chain reconstruction, the contact
detector and the InEKF (:class:`~hlip.sim.estimators.cassie_inekf.CassieEstimator`) run alongside on the
same simulation; nothing they compute reaches the controller. (``closed_loop=True``,
``--closed-loop``: an experiment in this harness only, the controller reads the estimator's
observation instead; the walk CLI is unchanged.)

Reported (:class:`EstimationReport`): the pelvis velocity error rms [m/s] (world frame, estimate
against ``qvel[0:3]``), the mean true pelvis velocity (x, y) over the last 2 s [m/s],
the yaw drift (final and largest yaw of ``R_hat R^T``) [rad], the position
drift (final and largest |p_hat - p|) [m], and the touchdown detection delays against MuJoCo's
contacts (ground truth, used only here): a *step* is the first contact of a foot after at least
``min_air_s`` without one; it is detected if the detector's touchdown falls within
``[-match_window_s, +match_window_s]`` of it; the detector's other touchdowns count as false.

    .venv/bin/python -m hlip.experiments.estimation --duration 60 --velocity 0.2 0 [--uneven] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import mujoco
import numpy as np

from hlip.config import to_dict
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import SensorConfig
from hlip.robots.cassie.terrain import TerrainConfig, uneven_ground_model
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import CassieEstimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.estimators.evaluation import EstimationMonitor
from hlip.sim.loop import warm_up
from hlip.sim.walk import FALL_HEIGHT_M, WalkConfig, controller_config

__all__ = ["EstimationEval", "EstimationReport", "evaluate", "main"]


@dataclass(frozen=True)
class EstimationEval:
    """One evaluation run: the walk, the terrain (None: the flat Menagerie scene) and the estimator."""

    walk: WalkConfig = field(
        default_factory=lambda: WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0))
    )
    terrain: TerrainConfig | None = None
    # the harness studies the noisy sensor model by default (the walk tree's default is ideal)
    estimator: EstimatorConfig = field(
        default_factory=lambda: EstimatorConfig(name="inekf", sensors=SensorConfig(mode="noisy"))
    )
    min_air_s: float = 0.1
    match_window_s: float = 0.02
    closed_loop: bool = False  # feed the estimator's observation to the controller (an experiment)


@dataclass
class EstimationReport:
    """Figures of one run (see the module docstring); ``config`` is the run's configuration."""

    config: dict[str, Any]
    duration_s: float
    fell: bool
    velocity_rms_error_m_s: float
    velocity_rms_error_xyz_m_s: list[float]
    yaw_drift_rad: float
    yaw_drift_max_rad: float
    position_drift_m: float
    position_drift_max_m: float
    touchdown: dict[str, Any]
    tick_us: dict[str, float]
    final_velocity_m_s: list[float]
    velocity_error_series: list[float] = field(default_factory=list, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The report as JSON, with the ``"estimator"`` block in the layout the walk CLI's JSON will
        carry (issue 10: kind, velocity rms error, yaw drift, position drift)."""
        d = dataclasses.asdict(self)
        d.pop("velocity_error_series")
        d["estimator"] = {
            "kind": "inekf",
            "sensors": self.config["estimator"]["sensors"]["mode"],
            "velocity_rms_error_m_s": self.velocity_rms_error_m_s,
            "yaw_drift_rad": self.yaw_drift_rad,
            "position_drift_m": self.position_drift_m,
        }
        return d


def evaluate(ev: EstimationEval, *, progress: bool = False) -> EstimationReport:
    """Run ``ev`` and return its report."""
    if ev.terrain is None:
        model = load_model(ev.walk.robot.model)
    else:
        model, _ = uneven_ground_model(ev.terrain)
    warm_up(model)
    backend = MujocoBackend(model)
    controller = CassieController(model, controller_config(ev.walk))
    obs = backend.reset()
    d = backend.data
    mujoco.mj_forward(model, d)
    est = CassieEstimator(model, ev.estimator, d, d.qpos[0:3].copy())
    n = round(ev.walk.duration / backend.dt_s)
    mon = EstimationMonitor(model, d, n)
    vtrue = np.zeros((n, 2))
    tick = np.zeros(n)
    fell = False
    k = 0
    for i in range(n):
        cmd, _ = controller.step(obs)
        obs = backend.step(cmd.torques_nm)
        t0 = time.perf_counter()
        eo = est.tick(d, cmd.torques_nm)
        tick[i] = time.perf_counter() - t0
        if ev.closed_loop:
            obs = eo
        vtrue[i] = d.qvel[0:2]
        mon.record(est, eo)
        k = i + 1
        if progress and i % 2000 == 0:
            print(f"t = {d.time:5.1f} s  |v err| = {np.linalg.norm(mon.verr[i]):.3f}", file=sys.stderr)
        if d.qpos[2] < FALL_HEIGHT_M or not np.all(np.isfinite(d.qpos)):
            fell = True
            break
    tick = tick[:k]
    fig = mon.summary(ev.walk.stand_time, ev.min_air_s, ev.match_window_s)
    return EstimationReport(
        config={
            "walk": to_dict(ev.walk),
            "terrain": dataclasses.asdict(ev.terrain) if ev.terrain else None,
            "estimator": dataclasses.asdict(ev.estimator),
            "min_air_s": ev.min_air_s,
            "match_window_s": ev.match_window_s,
            "closed_loop": ev.closed_loop,
        },
        duration_s=float(mon.t[k - 1]) if k else 0.0,
        fell=fell,
        **fig,
        tick_us={
            "median": float(np.median(tick) * 1e6),
            "p99": float(np.percentile(tick, 99) * 1e6),
        },
        final_velocity_m_s=[float(x) for x in vtrue[max(0, k - 4000) : k].mean(axis=0)] if k else [0.0, 0.0],
        velocity_error_series=[float(x) for x in np.linalg.norm(mon.verr[:k], axis=1)[::20]],
    )


_SUMMARY_KEYS = (
    "duration_s",
    "fell",
    "velocity_rms_error_m_s",
    "velocity_rms_error_xyz_m_s",
    "yaw_drift_rad",
    "yaw_drift_max_rad",
    "position_drift_m",
    "position_drift_max_m",
    "tick_us",
    "final_velocity_m_s",
)


def main(argv: list[str] | None = None) -> int:
    """Command line: run one evaluation and print its figures."""
    p = argparse.ArgumentParser(
        prog="python -m hlip.experiments.estimation", description=__doc__.split("\n")[0]
    )
    p.add_argument("--sagittal", default="p1", choices=("p1", "p2"))
    p.add_argument("--coronal", default="p2", choices=("p1", "p2"))
    p.add_argument("--velocity", nargs=2, type=float, default=(0.2, 0.0), metavar=("VX", "VY"))
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--sensors", default="noisy", choices=("ideal", "noisy"))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--contact", default="momentum", choices=("momentum", "spring"), help="estimator.contact.method"
    )
    p.add_argument("--uneven", action="store_true", help="the +-5 cm stepping-stone world")
    p.add_argument(
        "--closed-loop", action="store_true", help="the controller reads the estimator's observation"
    )
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    sensors: Literal["ideal", "noisy"] = a.sensors
    ev = EstimationEval(
        walk=WalkConfig(
            sagittal=a.sagittal, coronal=a.coronal, velocity=tuple(a.velocity), duration=a.duration
        ),
        terrain=TerrainConfig(seed=a.seed) if a.uneven else None,
        estimator=EstimatorConfig(
            sensors=dataclasses.replace(EstimatorConfig().sensors, mode=sensors, seed=a.seed),
            contact=ContactConfig(method=a.contact),
        ),
        closed_loop=a.closed_loop,
    )
    rep = evaluate(ev, progress=not a.json)
    out = rep.to_json()
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        for key in _SUMMARY_KEYS:
            print(f"{key}: {out[key]}")
        print("touchdown:", {k: v for k, v in out["touchdown"].items() if k != "delays_ms"})
        print("delays_ms:", out["touchdown"]["delays_ms"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
