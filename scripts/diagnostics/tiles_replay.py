"""Record a tile (or flat) walk's sensor samples and commands, and replay the estimator on them offline.

``record``: runs :func:`hlip.experiments.estimation.evaluate`'s loop (open or closed loop) and saves,
per tick, ``data.sensordata``, the commanded torques, MuJoCo's foot contacts (the scorer's ground
truth), the true joint positions and the joint-limit constraint torques (``qfrc_constraint`` of the
limit rows, for diagnosis only). ``replay``: a fresh :class:`CassieEstimator` with the given contact
settings on the recorded samples (the same sensor seed gives the same noise), scored by
:func:`hlip.sim.estimators.evaluation.match_touchdowns`. Open loop the replay gives the run's own
figures exactly; closed loop it shows what a detector would have said on that run's motion.

    .venv/bin/python scripts/diagnostics/tiles_replay.py record /tmp/t0.npz --seed 0 [--flat] [--closed-loop]
    .venv/bin/python scripts/diagnostics/tiles_replay.py replay /tmp/t0.npz [--set force_on_weight=0.2]
"""

from __future__ import annotations

import argparse
import json

import mujoco
import numpy as np

from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import SensorConfig
from hlip.robots.cassie.terrain import TerrainConfig, uneven_ground_model
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import CassieEstimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.estimators.evaluation import match_touchdowns
from hlip.sim.loop import warm_up
from hlip.sim.walk import FALL_HEIGHT_M, WalkConfig, controller_config

__all__ = ["main"]


def _model(seed: int, flat: bool) -> mujoco.MjModel:
    return load_model() if flat else uneven_ground_model(TerrainConfig(seed=seed))[0]


def _walk(a: argparse.Namespace) -> WalkConfig:
    return WalkConfig(sagittal=a.sagittal, coronal=a.coronal, velocity=tuple(a.velocity), duration=a.duration)


def _est_cfg(seed: int, contact: ContactConfig) -> EstimatorConfig:
    return EstimatorConfig(name="inekf", sensors=SensorConfig(mode="noisy", seed=seed), contact=contact)


def _contact(sets: list[str]) -> ContactConfig:
    kw: dict[str, object] = {}
    for s in sets:
        k, v = s.split("=", 1)
        cur = getattr(ContactConfig(), k)
        kw[k] = type(cur)(v) if not isinstance(cur, str) else v
    return ContactConfig(**kw)  # type: ignore[arg-type]


def record(a: argparse.Namespace) -> None:
    model = _model(a.seed, a.flat)
    warm_up(model)
    backend = MujocoBackend(model)
    walk = _walk(a)
    ctl = CassieController(model, controller_config(walk))
    obs = backend.reset()
    d = backend.data
    mujoco.mj_forward(model, d)
    sd0 = d.sensordata.copy()
    est = CassieEstimator(model, _est_cfg(a.seed, _contact(a.set)), d, d.qpos[0:3].copy())
    feet = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
    n = round(walk.duration / backend.dt_s)
    sd, tau, tc, det, qpos, lim, load, t = [], [], [], [], [], [], [], []
    fell = False
    for _ in range(n):
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
        eo = est.tick(d, cmd.torques_nm)
        if a.closed_loop:
            obs = eo
        t.append(d.time)
        sd.append(d.sensordata.copy())
        tau.append(np.asarray(cmd.torques_nm, dtype=float).copy())
        c = np.zeros(2, bool)
        for i in range(d.ncon):
            con = d.contact[i]
            for leg, g in enumerate(feet):
                other = con.geom2 if con.geom1 == g else con.geom1 if con.geom2 == g else -1
                if other >= 0 and int(model.geom_bodyid[other]) == 0:
                    c[leg] = True
        tc.append(c)
        det.append(est.contact.contact.copy())
        qpos.append(d.qpos.copy())
        f = np.zeros(model.nv)
        for r in range(d.nefc):
            if d.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT:
                j = d.efc_id[r]
                f[model.jnt_dofadr[j]] += d.efc_force[r]
        lim.append(f)
        load.append(np.concatenate([est.contact.load_n, est.contact.load_held_n, est.contact.load_free_n]))
        if d.qpos[2] < FALL_HEIGHT_M:
            fell = True
            break
    np.savez_compressed(
        a.out, sd0=sd0, sd=np.array(sd), tau=np.array(tau), truth=np.array(tc), det=np.array(det),
        qpos=np.array(qpos), lim=np.array(lim), load=np.array(load), t=np.array(t),
        meta=json.dumps({"seed": a.seed, "flat": a.flat, "closed_loop": a.closed_loop, "fell": fell,
                         "walk": [a.sagittal, a.coronal, list(a.velocity), a.duration], "set": a.set}),
    )  # fmt: skip
    td = match_touchdowns(np.array(t), np.array(tc), np.array(det), 0.1, 0.02, walk.stand_time)
    print(json.dumps({"fell": fell, "t_end": t[-1], **_brief(td)}))


def _brief(td: dict) -> dict:
    keys = ("steps", "detected", "within_5ms", "false_in_swing", "liftoffs_in_stance", "false_touchdowns")
    out = {k: td[k] for k in keys}
    out["delays"] = (min(td["delays_ms"]), max(td["delays_ms"])) if td["delays_ms"] else None
    out["late"] = td["late"]
    out["missed"] = len(td["missed"])
    return out


def replay_run(path: str, contact: ContactConfig, keep: bool = False) -> dict:
    """The estimator with ``contact`` on the recording at ``path``: the scorer's figures (and, with
    ``keep``, the per-tick loads and flags)."""
    z = dict(np.load(path))  # each key read once (an NpzFile decompresses on every access)
    meta = json.loads(str(z["meta"]))
    model = _model(meta["seed"], meta["flat"])
    d = mujoco.MjData(model)
    d.sensordata[:] = z["sd0"]
    est = CassieEstimator(model, _est_cfg(meta["seed"], contact), d, z["qpos"][0, 0:3].copy())
    t = z["t"]
    det = np.zeros((t.size, 2), bool)
    loads = np.zeros((t.size, 6))
    verr = np.zeros((t.size, 3))
    v_true = np.diff(z["qpos"][:, 0:3], axis=0, prepend=z["qpos"][:1, 0:3]) / float(model.opt.timestep)
    for i in range(t.size):
        d.sensordata[:] = z["sd"][i]
        d.time = t[i]
        obs = est.tick(d, z["tau"][i])
        verr[i] = obs.v_pelvis_in_world_m_s - v_true[i]
        det[i] = est.contact.contact
        loads[i, :2] = est.contact.load_n
        loads[i, 2:4] = est.contact.load_held_n
        loads[i, 4:] = getattr(est.contact, "load_free_n", 0.0)  # (absent on trees before the stop-free fit)
    td = match_touchdowns(t, z["truth"], det, 0.1, 0.02, 1.0)
    out = _brief(td)
    # the pelvis velocity error (truth from qpos differences: Euler's q_k+1 = q_k + dt qd_k+1)
    out["velocity_rms_error_m_s"] = float(np.sqrt(np.mean(np.sum(verr[1:] ** 2, axis=1))))
    out["final_velocity_m_s"] = [float(x) for x in v_true[-4000:, 0:2].mean(axis=0)]  # last 2 s, pelvis
    out["t_end"] = float(t[-1])
    if keep:
        out["_det"], out["_loads"] = det, loads
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("mode", choices=("record", "replay"))
    p.add_argument("out")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--flat", action="store_true")
    p.add_argument("--closed-loop", action="store_true")
    p.add_argument("--sagittal", default="p1")
    p.add_argument("--coronal", default="p2")
    p.add_argument("--velocity", nargs=2, type=float, default=(0.2, 0.0))
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--set", action="append", default=[], help="ContactConfig field=value")
    p.add_argument("--save", default=None, help="replay: save the detector's flags and loads (.npz)")
    a = p.parse_args()
    if a.mode == "record":
        record(a)
    else:
        r = replay_run(a.out, _contact(a.set), keep=a.save is not None)
        if a.save is not None:
            np.savez_compressed(a.save, det=r.pop("_det"), loads=r.pop("_loads"))
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
