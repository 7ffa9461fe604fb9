"""The swing foot's height against its target, and when it lands (issue 9, diagnosis (f)).

Reads a walk log (``hlip cassie walk ... --log FILE``: FILE.npz with qpos / qvel / domain /
stance per tick) and, for every SSP from ``--from`` on, prints its duration and the swing foot
centre's height above the stance foot minus the target (``hlip.planner.swing_height_target`` from
the lift-off height, the gait constants of the log's config) at 0.5 / 0.7 / 0.8 / 0.9 T_SSP, then the
mean per stance. A foot above its target lands late, one below it early.

    hlip cassie walk --sagittal p1 --coronal p2 --velocity 0.6 0.2 --log /tmp/d
    .venv/bin/python scripts/diagnostics/swing_height.py /tmp/d
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from hlip.config import from_dict
from hlip.domain import Domain
from hlip.planner import GaitParams, swing_height_target
from hlip.robots.cassie import load_model
from hlip.robots.cassie.kinematics import I_HEEL, I_TOE, CassieKinematics

__all__ = ["main"]

FRACTIONS = (0.5, 0.7, 0.8, 0.9)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", help="walk log path without extension (FILE of --log FILE)")
    ap.add_argument("--from", dest="t_from", type=float, default=5.5, help="first SSP start [s]")
    args = ap.parse_args(argv)
    d = np.load(args.log + ".npz")
    with open(args.log + ".json") as fh:
        meta = json.load(fh)
    gp = from_dict(GaitParams, meta["config"]["planner"]["gait"])
    kin = CassieKinematics(load_model())
    t, dom, stance, qpos, qvel = d["t"], d["domain"], d["stance"], d["qpos"], d["qvel"]
    ssp = dom == int(Domain.SSP)
    starts = np.flatnonzero(ssp[1:] & ~ssp[:-1]) + 1
    ends = np.flatnonzero(~ssp[1:] & ssp[:-1]) + 1
    dt = float(t[1] - t[0])
    per: dict[str, list[list[float]]] = {"left": [], "right": []}
    at = " / ".join(f"{f:.1f}" for f in FRACTIONS)
    print(f"{'t [s]':>6} stance  T_SSP   height - target [mm] at {at} T_SSP")
    for a in starts:
        b = ends[ends > a]
        if t[a] < args.t_from or len(b) == 0:
            continue
        b = int(b[0])
        st = "left" if stance[a] == 0 else "right"
        sw = "right" if st == "left" else "left"

        def height(i: int, st: str = st, sw: str = sw) -> float:
            P = kin.update_state(qpos[i].copy(), qvel[i].copy()).p_points_m
            z_st = 0.5 * (P[I_TOE[st]][2] + P[I_HEEL[st]][2])
            return float(0.5 * (P[I_TOE[sw]][2] + P[I_HEEL[sw]][2]) - z_st)

        z0 = height(a)
        row = []
        for f in FRACTIONS:
            i = a + round(f * gp.t_ssp_s / dt)
            row.append(float("nan") if i >= b else height(i) - swing_height_target(gp, t[i] - t[a], z0)[0])
        dur = float(t[b] - t[a])
        per[st].append([dur, *row])
        print(f"{t[a]:6.2f} {st:>6}  {dur:.3f}   " + " / ".join(f"{1000 * x:+5.1f}" for x in row))
    for st, rows in per.items():
        if rows:
            m = np.nanmean(np.array(rows), axis=0)
            print(
                f"mean {st:>6}: T_SSP {m[0]:.3f} s, " + " / ".join(f"{1000 * x:+5.1f}" for x in m[1:]) + " mm"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
