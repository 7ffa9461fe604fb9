"""Why the narrow step's stance lasts longer (issue 9, diagnosis (g)): contacts, task conflicts, lean.

Runs one walk (truth estimator, the walking controller plus a probe) and, per SSP from ``--from`` on,
splits the steps into the stance whose swing foot makes the *narrow* step and the other one
(``|planned width|`` below / above the median), and prints per class:

* **leg-leg contacts** (hypothesis 1): MuJoCo contacts between a left-leg and a right-leg geom after
  each physics step (the model's leg capsules collide, contype 2 / 4): share of SSP ticks, the
  geoms, the penetration and the normal force (``mj_contactForce``);
* **task conflicts** (hypothesis 2): per SSP output the commanded acceleration (``yddot_d + mu_pd``,
  the CLF's LQR law of ``care_solution``), the QP's planned one (``J qdd + Jdot qd``) and the
  realised one (central difference of the measured ``J qdot``), as rms over late SSP and the
  regression ratio planned / commanded; the hip roll and yaw joints' distance to their ranges;
  the step width's distance to the leg-crossing limit;
* **geometry** (hypothesis 3): the swing leg's lateral lean (foot minus hip in y over the length),
  the swing foot's height above the stance foot minus its target, and the swing leg length's error.

    .venv/bin/python scripts/diagnostics/narrow_step.py p2 p2 -0.25 -0.25 --set planner.gait.model_error=off
    .venv/bin/python scripts/diagnostics/narrow_step.py p1 p2 0 0.3

``--set KEY=VALUE``: a dotted key of the run's config tree. One JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import mujoco
import numpy as np

from hlip.cli_config import parse_assignment
from hlip.config import set_dotted
from hlip.domain import Domain
from hlip.planner import swing_height_target
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.kinematics import I_HEEL, I_HIP, I_TOE
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.outputs import SSP_OUTPUTS
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import TruthEstimator
from hlip.sim.loop import LoopHooks, run_loop, warm_up
from hlip.sim.walk import WalkConfig, controller_config
from hlip.wbc.clf import care_solution

__all__ = ["main"]


def _leg_geoms(model: mujoco.MjModel) -> dict[int, str]:
    """Collision geoms of the legs -> "left" / "right" (by the body's name)."""
    out = {}
    for g in range(model.ngeom):
        if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
            continue
        name = model.body(model.geom_bodyid[g]).name
        for side in ("left", "right"):
            if name.startswith(side):
                out[g] = side
    return out


def _hinge_ranges(model: mujoco.MjModel, names: list[str]) -> dict[str, tuple[int, float, float]]:
    out = {}
    for n in names:
        j = model.joint(n)
        out[n] = (int(j.qposadr[0]), float(j.range[0]), float(j.range[1]))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sagittal")
    ap.add_argument("coronal")
    ap.add_argument("vx", type=float)
    ap.add_argument("vy", type=float)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--from", dest="t_from", type=float, default=5.5)
    ap.add_argument("--out", default=None, help="write the per-tick records to OUT.npz")
    a = ap.parse_args(argv)
    cfg = WalkConfig(sagittal=a.sagittal, coronal=a.coronal, velocity=(a.vx, a.vy), duration=a.duration)  # type: ignore[arg-type]
    for k, v in (parse_assignment(x) for x in a.set):
        cfg = set_dotted(cfg, k, v)
    model = load_model(cfg.robot.model)
    warm_up(model)
    backend = MujocoBackend(model)
    ctl = CassieController(model, controller_config(cfg))
    d = backend.data
    gp = cfg.planner.gait
    legs = _leg_geoms(model)
    leg_pairs = [
        (g1, g2) for g1, s1 in legs.items() for g2, s2 in legs.items() if s1 == "left" and s2 == "right"
    ]
    hinges = _hinge_ranges(model, [f"{s}-hip-{j}" for s in ("left", "right") for j in ("roll", "yaw")])
    P, _ = care_solution()
    force6 = np.zeros(6)
    ticks: list[dict[str, Any]] = []
    cur: dict[str, Any] = {}

    def on_tick(i: int, obs: Any, cmd: Any, info: Any) -> None:
        cur.clear()
        if info.domain != Domain.SSP or info.qp is None or not info.qp.ok:
            return
        inp, out, res, s = ctl.last_inputs, info.outputs, info.qp, ctl.kin._state
        st = "left" if int(info.stance) == 0 else "right"
        sw = "right" if st == "left" else "left"
        mu_pd = -(P[0, 1] * inp.e / inp.eps + P[1, 1] * inp.edot) / inp.eps
        pts = s.p_points_m
        foot = 0.5 * (pts[I_TOE[sw]] + pts[I_HEEL[sw]])
        z_st = 0.5 * (pts[I_TOE[st]][2] + pts[I_HEEL[st]][2])
        hip = pts[I_HIP[sw]]
        ts = obs.t_s - ctl.t_domain
        z_target = swing_height_target(gp, ts, ctl.swing_z0)[0]
        cur.update(
            t=obs.t_s, ts=ts, stance=st, names=SSP_OUTPUTS[st],
            ydd_ref=(inp.yddot_d + mu_pd).copy(), ydd_qp=(out.jac @ res.qdd + out.jdqd).copy(),
            ydot=(out.jac @ s.qvel).copy(), e=inp.e.copy(), edot=inp.edot.copy(),
            yd1=float(ctl._yd[1]), ff1=float(inp.yddot_d[1]), j1=out.jac[1].copy(), qdd_qp=res.qdd.copy(),
            width_plan=float(ctl._plan_arr[1]),
            lean=float((foot[1] - hip[1]) / np.linalg.norm(foot - hip)),
            height_err=float(foot[2] - z_st - z_target),
            hinge={n: float(obs_q) for n, obs_q in ((n, d.qpos[adr]) for n, (adr, _, _) in hinges.items())},
            tau_ratio=float(np.max(np.abs(res.tau_nm) / ctl.tau_max)),
        )  # fmt: skip

    feet = {backend._foot_geoms[0]: 0, backend._foot_geoms[1]: 1}
    springs = [
        int(model.joint(f"{sd}-{j}").qposadr[0]) for sd in ("left", "right") for j in ("shin", "heel-spring")
    ]
    spring_v = [
        int(model.joint(f"{sd}-{j}").dofadr[0]) for sd in ("left", "right") for j in ("shin", "heel-spring")
    ]
    every: list[tuple[float, ...]] = []

    def after_step(i: int, obs: Any) -> bool:
        if d.time >= a.t_from - 0.5:
            fz = [0.0, 0.0]
            for k in range(d.ncon):
                con = d.contact[k]
                f = feet.get(int(con.geom1), feet.get(int(con.geom2)))
                if f is not None and (int(con.geom1) == 0 or int(con.geom2) == 0):
                    mujoco.mj_contactForce(model, d, k, force6)
                    fz[f] += float(force6[0])
            every.append((d.time, int(ctl.domain), int(ctl.stance), *fz, *d.qpos[springs], *d.qvel[spring_v]))
        if cur:
            c = []
            for k in range(d.ncon):
                con = d.contact[k]
                s1, s2 = legs.get(int(con.geom1)), legs.get(int(con.geom2))
                if s1 is None or s2 is None or s1 == s2:
                    continue
                mujoco.mj_contactForce(model, d, k, force6)
                b1 = model.body(model.geom_bodyid[con.geom1]).name
                b2 = model.body(model.geom_bodyid[con.geom2]).name
                c.append((b1, b2, float(con.dist), float(force6[0])))
            cur["contacts"] = c
            if i % 10 == 0:  # the legs' closest approach (every 5 ms): min distance over the pairs
                cur["clearance"] = min(
                    mujoco.mj_geomDistance(model, d, g1, g2, 0.5, None) for g1, g2 in leg_pairs
                )
            cur["contrib"] = cur.pop("j1") * (d.qacc - cur.pop("qdd_qp"))
            g = backend._foot_geoms[0 if cur["stance"] == "right" else 1]
            cur["swing_floor"] = any(
                (int(d.contact[k].geom1) == g and int(d.contact[k].geom2) == 0)
                or (int(d.contact[k].geom2) == g and int(d.contact[k].geom1) == 0)
                for k in range(d.ncon)
            )
            ticks.append(dict(cur))
        return bool(d.qpos[2] < 0.5)

    run_loop(
        backend, TruthEstimator(), ctl, round(cfg.duration / backend.dt_s), LoopHooks(on_tick, after_step)
    )
    # ---- per SSP
    dt = backend.dt_s
    ssps: list[list[dict[str, Any]]] = []
    for tk in ticks:
        if tk["t"] < a.t_from:
            continue
        if not ssps or tk["ts"] < ssps[-1][-1]["ts"] or tk["stance"] != ssps[-1][-1]["stance"]:
            ssps.append([])
        ssps[-1].append(tk)
    ssps = [x for x in ssps if len(x) > 100]
    widths = np.array([abs(x[-1]["width_plan"]) for x in ssps])
    med = float(np.median(widths))
    result: dict[str, Any] = {
        "command": [a.vx, a.vy],
        "composition": f"{a.sagittal}-{a.coronal}",
        "sets": a.set,
    }
    result["fell"] = bool(d.qpos[2] < 0.5)
    for label, sel in (("narrow", widths < med), ("wide", widths >= med)):
        group = [x for x, m in zip(ssps, sel, strict=True) if m]
        if not group:
            continue
        r: dict[str, Any] = {"n_ssp": len(group), "stance": sorted({x[0]["stance"] for x in group})}
        r["t_ssp_mean"] = float(np.mean([x[-1]["ts"] + dt for x in group]))
        r["width_plan_mean"] = float(np.mean([abs(x[-1]["width_plan"]) for x in group]))
        r["width_plan_min"] = float(np.min([abs(x[-1]["width_plan"]) for x in group]))
        n_tick = sum(len(x) for x in group)
        con = [(x_, c) for x in group for x_ in x for c in x_["contacts"]]
        r["leg_contact_tick_share"] = sum(1 for x in group for x_ in x if x_["contacts"]) / n_tick
        r["leg_contact_ssp_share"] = sum(1 for x in group if any(x_["contacts"] for x_ in x)) / len(group)
        pairs: dict[str, int] = {}
        for _, c in con:
            key = f"{c[0]}/{c[1]}"
            pairs[key] = pairs.get(key, 0) + 1
        r["leg_contact_pairs"] = pairs
        r["leg_contact_max_force_n"] = max((c[3] for _, c in con), default=0.0)
        r["leg_clearance_min_mm"] = 1000 * min(x_.get("clearance", 1.0) for x in group for x_ in x)
        r["leg_contact_min_dist_mm"] = 1000 * min((c[2] for _, c in con), default=0.0)
        if con:
            r["leg_contact_ts_range"] = [min(x_["ts"] for x_, _ in con), max(x_["ts"] for x_, _ in con)]
        # task rows: commanded / planned / realised acceleration over 0.1 s .. end of the SSP
        names = group[0][0]["names"]
        names = [n.replace(group[0][0]["stance"], "stance").replace(
            "right" if group[0][0]["stance"] == "left" else "left", "swing") for n in names]  # fmt: skip
        ref, qp, real = [], [], []
        for x in group:
            yd = np.array([x_["ydot"] for x_ in x])
            acc = np.full_like(yd, np.nan)
            acc[1:-1] = (yd[2:] - yd[:-2]) / (2 * dt)
            for k, x_ in enumerate(x):
                if x_["ts"] >= 0.1 and 0 < k < len(x) - 1:
                    ref.append(x_["ydd_ref"])
                    qp.append(x_["ydd_qp"])
                    real.append(acc[k])
        ref_a, qp_a, real_a = np.array(ref), np.array(qp), np.array(real)
        rows = {}
        for j, n in enumerate(names):
            rr = float(np.dot(qp_a[:, j], ref_a[:, j]) / max(np.dot(ref_a[:, j], ref_a[:, j]), 1e-12))
            rows[n] = {
                "ref_rms": float(np.sqrt(np.mean(ref_a[:, j] ** 2))),
                "qp_minus_ref_rms": float(np.sqrt(np.mean((qp_a[:, j] - ref_a[:, j]) ** 2))),
                "real_minus_qp_rms": float(np.sqrt(np.mean((real_a[:, j] - qp_a[:, j]) ** 2))),
                "real_minus_qp_mean": float(np.mean(real_a[:, j] - qp_a[:, j])),
                "qp_over_ref": rr,
            }
        r["rows_late_ssp"] = rows
        # hinge margins (swing and stance hip roll / yaw) over the SSP
        margins = {}
        for n, (_, lo, hi) in hinges.items():
            q = np.array([x_["hinge"][n] for x in group for x_ in x])
            margins[n] = [float(np.degrees(np.min(q - lo))), float(np.degrees(np.min(hi - q)))]
        r["hinge_margin_deg_lo_hi"] = margins
        r["tau_ratio_max"] = float(max(x_["tau_ratio"] for x in group for x_ in x))
        for key in ("lean", "height_err"):
            prof = []
            for f in (0.3, 0.5, 0.7, 0.8, 0.9):
                vals = [min(x, key=lambda x_, f=f: abs(x_["ts"] - f * gp.t_ssp_s))[key] for x in group]
                prof.append(float(np.mean(vals)))
            r[f"{key}_at_0.3/0.5/0.7/0.8/0.9T"] = prof
        r["swing_length_err_mm_at_0.5/0.7/0.9T"] = [
            1000
            * float(
                np.mean([min(x, key=lambda x_, f=f: abs(x_["ts"] - f * gp.t_ssp_s))["e"][1] for x in group])
            )
            for f in (0.5, 0.7, 0.9)
        ]
        bins = np.arange(0.0, 0.40, 0.05)
        prof: dict[str, list[float]] = {
            k: [] for k in ("e1_mm", "edot1", "ff_missing", "real_minus_qp", "mu_pd1", "floor")
        }
        rows_b: list[list[tuple[float, ...]]] = [[] for _ in bins]
        for x in group:
            yd1 = np.array([x_["yd1"] for x_ in x])
            yd = np.array([x_["ydot"][1] for x_ in x])
            for k in range(1, len(x) - 1):
                x_ = x[k]
                b = int(x_["ts"] // 0.05)
                if b >= len(bins):
                    continue
                fd2 = (yd1[k + 1] - 2 * yd1[k] + yd1[k - 1]) / dt**2
                real = (yd[k + 1] - yd[k - 1]) / (2 * dt)
                mu = x_["ydd_ref"][1] - x_["ff1"]
                rows_b[b].append(
                    (
                        1000 * x_["e"][1],
                        x_["edot"][1],
                        fd2 - x_["ff1"],
                        real - x_["ydd_qp"][1],
                        mu,
                        float(x_["swing_floor"]),
                    )
                )
        for rb in rows_b:
            m = np.mean(np.array(rb), axis=0) if rb else [float("nan")] * 6
            for kk, vv in zip(prof, m, strict=True):
                prof[kk].append(round(float(vv), 3))
        r["profile_bins_0.05s"] = prof
        result[label] = r
    # ---- lift-off: the trailing foot's load and the springs, per SSP start (narrow / wide)
    ev = np.array(every)
    lo = {"narrow": [], "wide": []}
    for x, w in zip(ssps, widths, strict=True):
        t0 = x[0]["t"]
        sw = 0 if x[0]["stance"] == "right" else 1
        pre = ev[(ev[:, 0] < t0) & (ev[:, 0] >= t0 - 0.01)]
        post = ev[(ev[:, 0] >= t0) & (ev[:, 0] < t0 + 0.03)]
        at = ev[np.argmin(np.abs(ev[:, 0] - t0))]
        lo["narrow" if w < med else "wide"].append(
            [
                pre[:, 3 + sw].mean(),
                pre[:, 3 + (1 - sw)].mean(),
                post[:, 3 + sw].max(),
                float((post[:, 3 + sw] > 0).mean()),
                np.degrees(at[5 + 2 * sw]),
                np.degrees(at[6 + 2 * sw]),
                at[9 + 2 * sw],
                at[10 + 2 * sw],
            ]
        )
    keys = [
        "swing_fz_last10ms_n",
        "stance_fz_last10ms_n",
        "swing_fz_max_first30ms_n",
        "swing_floor_share_30ms",
        "swing_shin_deg_at_liftoff",
        "swing_heel_deg_at_liftoff",
        "swing_shin_rate",
        "swing_heel_rate",
    ]
    for lab, rows in lo.items():
        if rows and lab in result:
            result[lab]["liftoff"] = dict(
                zip(keys, np.round(np.mean(np.array(rows), axis=0), 3).tolist(), strict=True)
            )
    if a.out:
        keys_t = (
            "contrib",
            "t",
            "ts",
            "e",
            "edot",
            "ydd_ref",
            "ydd_qp",
            "ydot",
            "yd1",
            "ff1",
            "lean",
            "height_err",
            "swing_floor",
        )
        arr = {k: np.array([tk[k] for tk in ticks]) for k in keys_t}
        arr["stance_right"] = np.array([tk["stance"] == "right" for tk in ticks])
        arr["width_plan"] = np.array([tk["width_plan"] for tk in ticks])
        np.savez_compressed(a.out, every=ev, **arr)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
