"""Diagnosis of the touchdown placement error and the CLF row's activity (issue 9).

Runs the walking controller with a probe that records, at every SSP tick, the step target the
whole-body controller tracks (``y_d`` of the step-length / step-width rows), the target's velocity
fed to the QP, the swing step output and its velocity, the QP's planned output acceleration
(``J qdd_qp + Jdot qd``), the PD reference ``mu_pd`` and the CLF row's margin. Per composition it
prints the touchdown placement error as issue 9 defines it (realised step = new pivot minus old at
touchdown, minus the step target tracked at that moment; rms over the steps from command_time + 2 s
on) and the quantities that explain it.

    .venv/bin/python scripts/diagnostics/placement.py --gaits 2 4 --model-error off
    .venv/bin/python scripts/diagnostics/placement.py --gaits 2 --set planner.gait.cp1_pivot=virtual

``--set KEY=VALUE`` sets a dotted key of the run's config tree (:class:`hlip.sim.walk.WalkConfig`,
docs/config.md; experimental patches). Output: one JSON line per run on stdout (``--out`` writes the
per-tick probe arrays as .npz).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

import hlip.sim.walk as walk_mod
from hlip.cli_config import parse_assignment
from hlip.config import set_dotted
from hlip.domain import Domain
from hlip.robots.cassie.controller import CassieController
from hlip.sim.walk import WalkConfig
from hlip.wbc.clf import care_solution

__all__ = ["SEED_GAITS", "ProbeController", "analyse", "main"]

SEED_GAITS: dict[int, tuple[str, str, tuple[float, float]]] = {
    1: ("p1", "p2", (0.2, 0.0)),
    2: ("p2", "p1", (0.0, 0.2)),
    3: ("p2", "p2", (-0.25, -0.25)),
    4: ("p1", "p1", (0.25, -0.15)),
}


class ProbeController(CassieController):
    """The walking controller plus a per-tick record of the step rows and the CLF row."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.rec: dict[str, list[Any]] = {
            k: []
            for k in (
                "t", "ts", "domain", "stance", "yd", "yd_dot", "y", "ydot", "ydd_qp", "ydd_ref",
                "clf_margin", "clf_scale", "V", "delta", "tau",
            )
        }  # fmt: skip
        P, _ = care_solution()
        self._P = P

    def step(self, obs):  # type: ignore[no-untyped-def]
        cmd, info = super().step(obs)
        inp, prob, res = self.last_inputs, self.last_problem, info.qp
        r = self.rec
        assert inp is not None and prob is not None and res is not None
        r["t"].append(obs.t_s)
        r["ts"].append(obs.t_s - self.t_domain)
        r["domain"].append(info.domain)
        r["stance"].append(-1 if info.stance is None else int(info.stance))
        r["V"].append(prob.V)
        r["delta"].append(res.delta)
        r["tau"].append(res.tau_nm.copy())
        # CLF row: LgV Ay z - delta <= u (QPResult.clf_active: margin within CLF_ACTIVE_TOL)
        r["clf_margin"].append(res.clf_margin)
        r["clf_scale"].append(float(res.clf_active))
        if info.domain == Domain.SSP:
            out = info.outputs
            assert out is not None
            yd = self._yd
            ydd_target = self._yd_dot  # target velocity fed to the QP
            ydot = inp.edot + ydd_target
            ydd_qp = out.jac @ res.qdd + out.jdqd
            P = self._P
            n1 = inp.e / inp.eps
            mu_pd = -(P[0, 1] * n1 + P[1, 1] * inp.edot) / inp.eps
            r["yd"].append(yd[7:9].copy())
            r["yd_dot"].append(ydd_target[7:9].copy())
            r["y"].append(out.y[7:9].copy())
            r["ydot"].append(ydot[7:9].copy())
            r["ydd_qp"].append(ydd_qp[7:9].copy())
            r["ydd_ref"].append((inp.yddot_d + mu_pd)[7:9].copy())
        else:
            for k in ("yd", "yd_dot", "y", "ydot", "ydd_qp", "ydd_ref"):
                r[k].append(np.full(2, np.nan))
        return cmd, info

    def _ssp_targets(self, s, t):  # type: ignore[no-untyped-def]
        r = super()._ssp_targets(s, t)
        self._yd_dot = r[2]
        return r


def analyse(log: walk_mod.WalkLog, ctl: ProbeController, t_from: float) -> dict[str, Any]:
    """Placement error per step and its explanation (see the module docstring)."""
    rec = {k: np.asarray(v) for k, v in ctl.rec.items()}
    steps = [e for e in log.steps if e["t"] >= t_from]
    res: dict[str, Any] = {}
    if steps:
        el = np.array([e["step_length_td"] - e["desired_step_length"] for e in steps])
        ew = np.array([e["step_width_td"] - e["desired_step_width"] for e in steps])
        st = np.array([0 if e["stance"] in (0, "left") else 1 for e in steps])
        res["n_steps"] = len(steps)
        res["placement_rms"] = [float(np.sqrt(np.mean(el**2))), float(np.sqrt(np.mean(ew**2)))]
        res["placement_mean_by_stance"] = {
            "left": [float(el[st == 0].mean()), float(ew[st == 0].mean())],
            "right": [float(el[st == 1].mean()), float(ew[st == 1].mean())],
        }
        res["t_ssp_mean_sd"] = [
            float(np.mean([e["t_ssp"] for e in steps])),
            float(np.std([e["t_ssp"] for e in steps])),
        ]
    # per SSP: the last SSP tick (touchdown tick) tracking error of the step output (toe to toe),
    # the target motion over the last 0.15 s, the target velocity and the QP's acceleration share
    ssp = rec["domain"] == Domain.SSP
    idx = np.flatnonzero(ssp)
    ends = idx[np.flatnonzero(np.diff(idx) > 1)]  # last SSP tick before a DSP
    ends = ends[rec["t"][ends] >= t_from]
    td_err, td_move, td_rate, td_vel_err = [], [], [], []
    for k in ends:
        j0 = k
        while j0 > 0 and rec["domain"][j0 - 1] == Domain.SSP and rec["t"][k] - rec["t"][j0 - 1] <= 0.15:
            j0 -= 1
        td_err.append(rec["y"][k] - rec["yd"][k])
        td_move.append(rec["yd"][k] - rec["yd"][j0])
        yd = rec["yd"][j0 : k + 1]
        td_rate.append((yd[-1] - yd[-20]) / (rec["t"][k] - rec["t"][k - 19]))
        td_vel_err.append(rec["ydot"][k] - rec["yd_dot"][k])
    if ends.size:
        td_err_a, td_move_a = np.array(td_err), np.array(td_move)
        res["output_error_at_td_rms"] = np.sqrt(np.mean(td_err_a**2, axis=0)).tolist()
        res["output_error_at_td_mean"] = td_err_a.mean(axis=0).tolist()
        res["target_move_last_0.15s_mean_abs"] = np.abs(td_move_a).mean(axis=0).tolist()
        res["target_rate_at_td_mean_abs"] = np.abs(np.array(td_rate)).mean(axis=0).tolist()
        res["target_rate_fed_at_td_mean_abs"] = (
            np.abs(np.array([rec["yd_dot"][k] for k in ends])).mean(axis=0).tolist()
        )
        res["velocity_error_at_td_mean"] = np.array(td_vel_err).mean(axis=0).tolist()
    # the QP's planned step-width acceleration against the reference (yddot_d + mu_pd), late SSP
    late = ssp & (rec["ts"] > 0.15) & (rec["t"] >= t_from)
    if late.any():
        a_qp, a_ref = rec["ydd_qp"][late], rec["ydd_ref"][late]
        gain = [float(np.dot(a_qp[:, i], a_ref[:, i]) / np.dot(a_ref[:, i], a_ref[:, i])) for i in range(2)]
        res["qp_over_reference_acc_late_ssp"] = gain
    win = rec["t"] >= t_from
    act = rec["clf_scale"] > 0.5  # QPResult.clf_active
    res["clf_active_fraction_ssp"] = float(np.mean(act[win & ssp])) if (win & ssp).any() else 0.0
    dsp = rec["domain"] == Domain.DSP
    res["clf_active_fraction_dsp"] = float(np.mean(act[win & dsp])) if (win & dsp).any() else 0.0
    if (win & ssp).any():
        res["clf_margin_median_ssp"] = float(np.median(rec["clf_margin"][win & ssp]))
    res["slack_gt_1e-6_fraction"] = float(np.mean(rec["delta"][win] > 1e-6))
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gaits", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--command-time", type=float, default=3.5)
    ap.add_argument("--model-error", default=None, choices=["off", "w", "w+step"])
    ap.add_argument("--set", action="append", default=[], help="config tree KEY=VALUE (dotted)")
    ap.add_argument("--label", default="")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    sets = [parse_assignment(item) for item in a.set]
    if a.model_error is not None:
        sets.append(("planner.gait.model_error", a.model_error))
    for g in a.gaits:
        sag, cor, v = SEED_GAITS[g]
        wc = WalkConfig(
            sagittal=sag,  # type: ignore[arg-type]
            coronal=cor,  # type: ignore[arg-type]
            velocity=v,
            duration=a.duration,
            command_time=a.command_time,
        )
        for k, x in sets:
            wc = set_dotted(wc, k, x)
        holder: dict[str, ProbeController] = {}

        def make(model, cfg, _h=holder):  # type: ignore[no-untyped-def]
            c = ProbeController(model, cfg)
            _h["c"] = c
            return c

        walk_mod.CassieController = make  # type: ignore[assignment,misc]
        log = walk_mod.run_walk(wc)
        s = log.summary()
        row = {
            "label": a.label,
            "gait": g,
            "composition": wc.name,
            "command": list(v),
            "final_velocity_2s": s["final_velocity"],
            "final_velocity_4s": list(log.final_velocity(4.0)),
            "fell": s["fell"],
            "max_torque_ratio": s["max_torque_ratio"],
            "qp_failures": s["qp_failures"],
            "controller_ms_median": s["controller_ms"]["median"],
            "sets": dict(sets),
        }
        row["fall_time_s"] = log.fall_time_s
        row.update(analyse(log, holder["c"], min(a.command_time + 2.0, 0.5 * a.duration)))
        print(json.dumps(row), flush=True)
        if a.out:
            arrays = {k: np.asarray(x) for k, x in holder["c"].rec.items()}
            np.savez_compressed(f"{a.out}_gait{g}.npz", **arrays)
    return 0


if __name__ == "__main__":
    sys.exit(main())
