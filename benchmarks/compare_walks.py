"""Compare walking runs with a baseline: the behaviour-preservation check of a refactor.

Usage: ``python benchmarks/compare_walks.py BASELINE_DIR NEW_DIR [NAME ...]`` where each directory
holds ``NAME.summary.json`` (``hlip cassie walk --json`` output). For every run: the same number of
steps, the same stance sequence, touchdown (support switch) times equal to 1e-9 s, final velocities
within 1e-3 m/s per axis and the max torque ratio within 1e-3. Stances are read in either encoding
(0 / 1 floats of the old JSON, "left" / "right" of the new). Prints one line per run and a table;
exit status 1 when a run differs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

VEL_TOL = 1e-3  # [m/s]
TORQUE_TOL = 1e-3
TIME_TOL = 1e-9  # [s]


def _stance(value: Any) -> str:
    if isinstance(value, str):
        return value
    return "left" if int(value) == 0 else "right"


def compare(base: dict[str, Any], new: dict[str, Any]) -> tuple[bool, dict[str, Any]]:
    """Whether ``new`` reproduces ``base`` (see the module docstring) and the figures compared."""
    sb, sn = base["steps"], new["steps"]
    same_n = len(sb) == len(sn)
    stances = [_stance(e["stance"]) for e in sb] == [_stance(e["stance"]) for e in sn]
    dt = max((abs(a["t"] - b["t"]) for a, b in zip(sb, sn, strict=False)), default=0.0)
    dv = max(abs(a - b) for a, b in zip(base["final_velocity"], new["final_velocity"], strict=True))
    dtau = abs(base["max_torque_ratio"] - new["max_torque_ratio"])
    ok = same_n and stances and dt <= TIME_TOL and dv <= VEL_TOL and dtau <= TORQUE_TOL
    return ok, {
        "steps": (len(sb), len(sn)),
        "stances_equal": stances,
        "max_touchdown_dt_s": dt,
        "final_velocity": (base["final_velocity"], new["final_velocity"]),
        "max_dv_m_s": dv,
        "torque_ratio": (base["max_torque_ratio"], new["max_torque_ratio"]),
        "dtorque": dtau,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("baseline", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("names", nargs="*", default=["g1", "g2", "g3", "g4", "inplace"])
    a = p.parse_args(argv)
    bad = 0
    head = "run      steps(b/n) stances  max|dt_td| [s]  v_base (x, y)        v_new (x, y)"
    print(head + "         max|dv|   tau b/n")
    for name in a.names:
        base = json.loads((a.baseline / f"{name}.summary.json").read_text())
        new = json.loads((a.new / f"{name}.summary.json").read_text())
        ok, f = compare(base, new)
        bad += not ok
        vb, vn = f["final_velocity"]
        tb, tn = f["torque_ratio"]
        print(
            f"{name:8s} {f['steps'][0]:3d}/{f['steps'][1]:<3d}    "
            f"{'same' if f['stances_equal'] else 'DIFF':7s}  {f['max_touchdown_dt_s']:.1e}        "
            f"({vb[0]:+.4f}, {vb[1]:+.4f})   ({vn[0]:+.4f}, {vn[1]:+.4f})"
            f"   {f['max_dv_m_s']:.1e}   {tb:.4f}/{tn:.4f}  {'OK' if ok else 'DIFFERS'}"
        )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
