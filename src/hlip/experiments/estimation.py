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
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.terrain import TerrainConfig, uneven_ground_model
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import CassieEstimator, EstimatorConfig
from hlip.sim.estimators.lie import log_so3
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
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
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


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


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
    foot_geoms = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
    robot_bodies = set(range(1, model.nbody))
    foot_act = [cst.ACTUATORS.index(cst.joint(s, cst.FOOT_JOINT)) for s in cst.SIDES]
    n = round(ev.walk.duration / backend.dt_s)
    verr = np.zeros((n, 3))
    vtrue = np.zeros((n, 2))
    yaw = np.zeros(n)
    perr = np.zeros(n)
    truth_c = np.zeros((n, 2), bool)
    det_c = np.zeros((n, 2), bool)
    tick = np.zeros(n)
    t = np.zeros(n)
    fell = False
    k = 0
    for i in range(n):
        cmd, _ = controller.step(obs)
        obs = backend.step(cmd.torques_nm)
        t0 = time.perf_counter()
        eo = est.tick(d, cmd.torques_nm[foot_act])
        tick[i] = time.perf_counter() - t0
        if ev.closed_loop:
            obs = eo
        t[i] = d.time
        verr[i] = eo.v_pelvis_in_world_m_s - d.qvel[0:3]
        vtrue[i] = d.qvel[0:2]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, d.qpos[3:7])
        dR = est.pelvis_rotation() @ R.reshape(3, 3).T
        yaw[i] = _yaw(dR) if abs(log_so3(dR)[2]) < np.pi else np.nan
        perr[i] = float(np.linalg.norm(est.pelvis_position_m() - d.qpos[0:3]))
        for c in range(d.ncon):
            con = d.contact[c]
            for leg, g in enumerate(foot_geoms):
                other = con.geom2 if con.geom1 == g else con.geom1 if con.geom2 == g else -1
                if other >= 0 and int(model.geom_bodyid[other]) not in robot_bodies:
                    truth_c[i, leg] = True
        det_c[i] = est.contact.contact
        k = i + 1
        if progress and i % 2000 == 0:
            print(f"t = {d.time:5.1f} s  |v err| = {np.linalg.norm(verr[i]):.3f}", file=sys.stderr)
        if d.qpos[2] < FALL_HEIGHT_M or not np.all(np.isfinite(d.qpos)):
            fell = True
            break
    verr, yaw, perr, truth_c, det_c, tick, t = (a[:k] for a in (verr, yaw, perr, truth_c, det_c, tick, t))
    skip = np.ones(k, bool)  # the whole run counts (standing, stepping in place, walking)
    touch = _touchdowns(t, truth_c, det_c, ev.min_air_s, ev.match_window_s, ev.walk.stand_time)
    return EstimationReport(
        config={
            "walk": to_dict(ev.walk),
            "terrain": dataclasses.asdict(ev.terrain) if ev.terrain else None,
            "estimator": dataclasses.asdict(ev.estimator),
            "min_air_s": ev.min_air_s,
            "match_window_s": ev.match_window_s,
            "closed_loop": ev.closed_loop,
        },
        duration_s=float(t[-1]) if k else 0.0,
        fell=fell,
        velocity_rms_error_m_s=float(np.sqrt(np.mean(np.sum(verr[skip] ** 2, axis=1)))),
        velocity_rms_error_xyz_m_s=[float(x) for x in np.sqrt(np.mean(verr[skip] ** 2, axis=0))],
        yaw_drift_rad=float(yaw[-1]),
        yaw_drift_max_rad=float(np.nanmax(np.abs(yaw))),
        position_drift_m=float(perr[-1]),
        position_drift_max_m=float(perr.max()),
        touchdown=touch,
        tick_us={
            "median": float(np.median(tick) * 1e6),
            "p99": float(np.percentile(tick, 99) * 1e6),
        },
        final_velocity_m_s=[float(x) for x in vtrue[max(0, k - 4000) : k].mean(axis=0)] if k else [0.0, 0.0],
        velocity_error_series=[float(x) for x in np.linalg.norm(verr, axis=1)[::20]],
    )


def _touchdowns(
    t: np.ndarray, truth: np.ndarray, det: np.ndarray, min_air_s: float, window_s: float, t_min: float
) -> dict[str, Any]:
    """Match the true steps (first contact after ``min_air_s`` in the air) with detected touchdowns."""
    delays: list[float] = []
    missed: list[dict[str, float]] = []
    n_false = 0
    n_steps = 0
    dt = float(t[1] - t[0]) if t.size > 1 else 5e-4
    for leg in range(2):
        tc, dc = truth[:, leg], det[:, leg]
        air = 0.0
        steps = []
        for i in range(1, t.size):
            if tc[i] and not tc[i - 1] and air >= min_air_s and t[i] > t_min:
                steps.append(float(t[i]))
            air = 0.0 if tc[i] else air + dt
        rises = [float(t[i]) for i in range(1, t.size) if dc[i] and not dc[i - 1]]
        used: set[int] = set()
        for ts in steps:
            n_steps += 1
            cand = [j for j, tr in enumerate(rises) if abs(tr - ts) <= window_s and j not in used]
            if cand:
                used.add(cand[0])
                delays.append(rises[cand[0]] - ts)
            else:
                missed.append({"leg": float(leg), "t": ts})
        n_false += len(rises) - len(used)
    ms = np.array(delays) * 1e3
    return {
        "steps": n_steps,
        "detected": len(delays),
        "missed": missed,
        "false_touchdowns": n_false,
        "mean_delay_ms": float(ms.mean()) if ms.size else float("nan"),
        "max_delay_ms": float(ms.max()) if ms.size else float("nan"),
        "min_delay_ms": float(ms.min()) if ms.size else float("nan"),
        "within_5ms": int(np.sum(np.abs(ms) <= 5.0 + 1e-6)),  # |delay| <= 5 ms (ticks of 0.5 ms)
        "delays_ms": [round(float(x), 2) for x in ms],
    }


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
            sensors=dataclasses.replace(EstimatorConfig().sensors, mode=sensors, seed=a.seed)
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
