"""Per-step table of one walk at speed (issue 9, docs/cassie.md *Speed*).

Runs one walk with :class:`placement.ProbeController` and prints, per step from ``--from`` on: the
stance, the SSP duration against T_SSP, the step target's motion over the last 0.15 s of SSP, the
swing step output's tracking error on the touchdown tick, the realised step and the tracked target
(length, width) and the measured pre-impact H-LIP state.

    .venv/bin/python scripts/diagnostics/speed_steps.py p1 p1 1.0 0 [--set K=V]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from placement import ProbeController  # type: ignore[import-not-found]

import hlip.sim.walk as walk_mod
from hlip.cli_config import parse_assignment
from hlip.config import set_dotted
from hlip.domain import Domain
from hlip.sim.walk import WalkConfig

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sagittal")
    ap.add_argument("coronal")
    ap.add_argument("vx", type=float)
    ap.add_argument("vy", type=float)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--from", dest="t_from", type=float, default=5.5)
    a = ap.parse_args(argv)
    wc = WalkConfig(sagittal=a.sagittal, coronal=a.coronal, velocity=(a.vx, a.vy))  # type: ignore[arg-type]
    for k, x in (parse_assignment(s) for s in a.set):
        wc = set_dotted(wc, k, x)
    holder: dict[str, ProbeController] = {}

    law: list[np.ndarray] = []

    class Probe(ProbeController):  # type: ignore[misc]
        def step(self, obs):  # type: ignore[no-untyped-def]
            out = super().step(obs)
            law.append(np.array(self.last_desired_step, dtype=float))
            return out

    def make(model, cfg):  # type: ignore[no-untyped-def]
        holder["c"] = Probe(model, cfg, fused=False)
        return holder["c"]

    walk_mod.CassieController = make  # type: ignore[assignment,misc]
    log = walk_mod.run_walk(wc)
    rec = {k: np.asarray(v) for k, v in holder["c"].rec.items()}
    rec["law"] = np.asarray(law)
    ssp = rec["domain"] == Domain.SSP
    idx = np.flatnonzero(ssp)
    ends = idx[np.flatnonzero(np.diff(idx) > 1)]
    print(
        "  t_td stance t_ssp lawmv_l lawmv_w  err_l  err_w  real_l  trk_l  real_w  trk_w  x_pre vx_pre vy_pre"
    )
    for k in ends:
        t_td = rec["t"][k]
        if t_td < a.t_from:
            continue
        j0 = k
        while rec["domain"][j0 - 1] == Domain.SSP and t_td - rec["t"][j0 - 1] <= 0.15:
            j0 -= 1
        move = rec["law"][k] - rec["law"][j0]
        err = rec["y"][k] - rec["yd"][k]
        ev = min((e for e in log.steps if e["t"] > t_td), key=lambda e: e["t"], default=None)
        if ev is None:
            continue
        print(
            f"{t_td:6.3f} {ev['stance'][0]:>5} {ev['t_ssp']:.3f} {move[0]:+.3f} {move[1]:+.3f} "
            f"{err[0]:+.3f} {err[1]:+.3f} {ev['step_length_td']:+.3f} {ev['tracked_step_length']:+.3f} "
            f"{ev['step_width_td']:+.3f} {ev['tracked_step_width']:+.3f} {ev['x_pre']:+.3f} "
            f"{ev['vx_pre']:+.3f} {ev['vy_pre']:+.3f}"
        )
    s = log.summary()
    print(
        json.dumps(
            {
                "final_2s": s["final_velocity"],
                "final_4s": list(log.final_velocity(4.0)),
                "fell": s["fell"],
                "placement": s["placement_error_rms"],
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
