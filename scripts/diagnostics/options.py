"""The seed gaits and single envelope commands under a combination of config options (issue 9).

Runs each seed gait (docs/cassie.md: g1 sP1-cP2 (0.2, 0), g2 sP2-cP1 (0, 0.2), g3 sP2-cP2 (-0.25,
-0.25), g4 sP1-cP1 (0.25, -0.15)) with the compensation on, with ``model_error="off"`` and with the
CLF-QP, and/or the given ``--case`` commands, 10 s, command at 3.5 s, all with the ``--set``
assignments, on a process pool. One JSON line per run: the final velocity over the last 2 s and the
last 4 s (``WalkLog.final_velocity``), whether each is within max(0.05 m/s, 15 %) per axis, the fall,
the placement rms [cm] and the saturated share of the ticks [%].

    .venv/bin/python scripts/diagnostics/options.py --seeds --set planner.gait.touchdown_time=realised
    .venv/bin/python scripts/diagnostics/options.py --case p1 p2 0.6 0.2 --jobs 1
"""

from __future__ import annotations

import argparse
import json
from multiprocessing import Pool
from typing import Any

from hlip.cli_config import parse_assignment
from hlip.config import set_dotted
from hlip.sim.walk import WalkConfig, run_walk

__all__ = ["MODES", "SEED_GAITS", "main"]

SEED_GAITS: dict[int, tuple[str, str, tuple[float, float]]] = {
    1: ("p1", "p2", (0.2, 0.0)),
    2: ("p2", "p1", (0.0, 0.2)),
    3: ("p2", "p2", (-0.25, -0.25)),
    4: ("p1", "p1", (0.25, -0.15)),
}
MODES: dict[str, dict[str, str]] = {
    "on": {},
    "off": {"planner.gait.model_error": "off"},
    "clf": {"wbc.weights.formulation": "clf"},
}


def _within(v: float, target: float) -> bool:
    return abs(v - target) <= max(0.05, 0.15 * abs(target))


def _run(job: tuple[list[tuple[str, Any]], str, str, str, tuple[float, float]]) -> dict[str, Any]:
    sets, mode, sagittal, coronal, velocity = job
    cfg = WalkConfig(sagittal=sagittal, coronal=coronal, velocity=velocity)  # type: ignore[arg-type]
    for key, value in [*sets, *MODES[mode].items()]:
        cfg = set_dotted(cfg, key, value)
    log = run_walk(cfg)
    s = log.summary()
    out: dict[str, Any] = {"mode": mode, "composition": s["composition"], "command": list(velocity)}
    out["fell"] = s["fell"]
    for window in (2.0, 4.0):
        v = log.final_velocity(window)
        out[f"last_{window:.0f}s"] = [round(x, 3) for x in v]
        out[f"within_{window:.0f}s"] = bool(
            not s["fell"] and _within(v[0], velocity[0]) and _within(v[1], velocity[1])
        )
    p = s["placement_error_rms"]
    out["placement_cm"] = [round(100 * p["step_length"], 2), round(100 * p["step_width"], 2)]
    out["saturation_pct"] = round(100 * s["saturation_fraction"], 2)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", action="store_true", help="the four seed gaits, modes on / off / clf")
    ap.add_argument("--case", nargs=4, action="append", default=[], metavar=("SAG", "COR", "VX", "VY"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    sets = [parse_assignment(a) for a in args.set]
    jobs = []
    if args.seeds:
        jobs += [(sets, m, a, b, v) for m in MODES for a, b, v in SEED_GAITS.values()]
    jobs += [(sets, "on", a, b, (float(vx), float(vy))) for a, b, vx, vy in args.case]
    with Pool(args.jobs) as pool:
        for row in pool.imap(_run, jobs):
            print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
