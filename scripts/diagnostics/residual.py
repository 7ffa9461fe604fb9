"""Where the step-to-step residual w comes from (issue 9, diagnosis (c)): SSP or DSP + impact.

For every step of a run it takes the measured H-LIP state (``WalkingController._hlip_state``: x about
the stance ankle, y about the stance foot centre, velocities from the angular momentum about the
pivot) at the start of SSP (X+, right after the support switch) and at touchdown (X-), and splits
the robot's deviation from the H-LIP into

* SSP: ``X-_measured - Phi(T) X+_measured`` with T the measured SSP duration (``ssp_T``) and with
  the nominal T_SSP (``ssp_nominal``: includes the timing), seed Eq. 3 about the real pivot;
* DSP + impact: ``X+_{k+1} - (x- + v- T_DSP - u, v-)`` with u the realised step at touchdown (seed
  Eq. 4 and the pivot switch).

Means per stance over the steps from command_time + 2 s, printed as one JSON line per run:

    .venv/bin/python scripts/diagnostics/residual.py --gait 3 --model-error off
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

import hlip.sim.walk as walk_mod
from hlip.config import set_dotted
from hlip.robots.cassie.controller import CassieController
from hlip.sim.walk import WalkConfig

__all__ = ["main"]

SEED_GAITS: dict[int, tuple[str, str, tuple[float, float]]] = {
    1: ("p1", "p2", (0.2, 0.0)),
    2: ("p2", "p1", (0.0, 0.2)),
    3: ("p2", "p2", (-0.25, -0.25)),
    4: ("p1", "p1", (0.25, -0.15)),
}


class _Probe(CassieController):
    """Records the measured H-LIP state at every SSP start."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.starts: list[tuple[float, int, tuple[float, float, float, float]]] = []

    def _start_ssp(self, s, t):  # type: ignore[no-untyped-def]
        super()._start_ssp(s, t)
        self.starts.append((t, int(self.stance), self._hlip_state(s)))


def _flow(lam: float, p: float, v: float, T: float) -> tuple[float, float]:
    c, sh = math.cosh(lam * T), math.sinh(lam * T)
    return c * p + sh / lam * v, lam * sh * p + c * v


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gait", type=int, default=3, choices=sorted(SEED_GAITS))
    ap.add_argument("--model-error", default="off", choices=["off", "w", "w+step"])
    ap.add_argument("--velocity", type=float, nargs=2, default=None, help="override the command")
    a = ap.parse_args(argv)
    sag, cor, v = SEED_GAITS[a.gait]
    if a.velocity is not None:
        v = (a.velocity[0], a.velocity[1])
    wc = WalkConfig(sagittal=sag, coronal=cor, velocity=v)  # type: ignore[arg-type]
    wc = set_dotted(wc, "planner.gait.model_error", a.model_error)
    holder: dict[str, _Probe] = {}

    def make(model, cfg, _h=holder):  # type: ignore[no-untyped-def]
        _h["c"] = _Probe(model, cfg)
        return _h["c"]

    walk_mod.CassieController = make  # type: ignore[assignment,misc]
    log = walk_mod.run_walk(wc)
    ctl = holder["c"]
    gait = ctl.cfg.planner.gait
    lam, t_dsp, t_nom = gait.hlip().lam, gait.t_dsp_s, gait.t_ssp_s
    # step events are emitted at the DSP end, right before the next SSP start (same tick)
    starts = {round(t, 6): (st, X) for t, st, X in ctl.starts}
    rows: dict[str, list[list[float]]] = {"ssp_T": [], "ssp_nominal": [], "dsp": []}
    stances: list[int] = []
    prev_start: tuple[float, float, float, float] | None = None
    t0 = wc.command_time + 2.0
    for e in log.steps:
        start = starts.get(round(e["t"], 6))
        Xm = (e["x_pre"], e["vx_pre"], e["y_pre"], e["vy_pre"])
        if prev_start is not None and e["t"] >= t0:
            ssp_T, ssp_n = [], []
            for p in (0, 2):
                for T, out in ((e["t_ssp"], ssp_T), (t_nom, ssp_n)):
                    pp, vv = _flow(lam, prev_start[p], prev_start[p + 1], T)
                    out += [Xm[p] - pp, Xm[p + 1] - vv]
            rows["ssp_T"].append(ssp_T)
            rows["ssp_nominal"].append(ssp_n)
            if start is not None:
                Xp = start[1]
                u = (e["step_length_td"], e["step_width_td"])
                d = []
                for i, p in enumerate((0, 2)):
                    d += [Xp[p] - (Xm[p] + Xm[p + 1] * t_dsp - u[i]), Xp[p + 1] - Xm[p + 1]]
                rows["dsp"].append(d)
                stances.append(0 if e["stance"] in (0, "left") else 1)
        prev_start = start[1] if start is not None else None
    out: dict[str, Any] = {
        "gait": a.gait,
        "command": list(v),
        "model_error": a.model_error,
        "final_velocity_2s": list(log.final_velocity(2.0)),
        "fell": log.fell(),
        "keys": "[x, vx, y, vy] residual means (left stance SSP, right stance SSP) [m, m/s]",
    }
    st = np.array(stances)
    for k, r in rows.items():
        arr = np.array(r[: len(st)])
        if arr.size:
            out[k] = {
                "left": np.round(arr[st == 0].mean(axis=0), 4).tolist(),
                "right": np.round(arr[st == 1].mean(axis=0), 4).tolist(),
                "sd": np.round(arr.std(axis=0), 4).tolist(),
            }
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
