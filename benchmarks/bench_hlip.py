"""Throughput of the H-LIP core: numpy-vectorised batches vs a plain Python loop, timed side by side.

Measures, for the default :class:`~hlip.params.HLIPParams`:

* step-to-step evaluations/s: :func:`hlip.step_to_step` on a batch of N pre-impact states and step
  lengths in one call, vs one call per state in a Python loop;
* P1 orbit computations/s: :func:`hlip.orbits.p1_boundary_arrays` on N velocities vs :func:`hlip.p1_orbit`
  in a loop;
* P2 orbit computations/s: :func:`hlip.orbits.p2_boundary_arrays` vs :func:`hlip.p2_orbit` in a loop;
* closed-loop steps/s: N independent states advanced by the deadbeat P1 law (Eq. 13 with K*) and the
  step-to-step map, vectorised vs looped.

Each timing is the best of ``--repeat`` runs; the loop runs over ``--loop-n`` items (a subset, since it
is slow) and rates are per item. The vectorised and looped results are checked to agree.

Usage: ``python benchmarks/bench_hlip.py [--n 200000] [--loop-n 5000] [--repeat 5] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hlip import HLIPParams, P1Stepping, p1_orbit, p2_orbit, step_to_step
from hlip.orbits import p1_boundary_arrays, p2_boundary_arrays

__all__ = ["main", "run_benchmarks"]


def _best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run_benchmarks(n: int, loop_n: int, repeat: int, seed: int = 0) -> list[dict[str, Any]]:
    """Run every case; return one record per case with rates [items/s] and the speed-up."""
    p = HLIPParams()
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.2, 0.2, n)
    v = rng.uniform(-1.0, 1.0, n)
    lengths = rng.uniform(-0.3, 0.3, n)
    vd = rng.uniform(-1.0, 1.0, n)
    xl = rng.uniform(-0.1, 0.1, n)
    m = min(loop_n, n)
    ctrl = P1Stepping(p, 0.5)
    records: list[dict[str, Any]] = []

    def record(
        name: str, vec: Callable[[], Any], loop: Callable[[], Any], check: Callable[[Any, Any], bool]
    ) -> None:
        tv, out_v = _best(vec, repeat)
        tl, out_l = _best(loop, max(1, repeat // 2))
        if not check(out_v, out_l):
            raise AssertionError(f"{name}: vectorised and looped results differ")
        rv, rl = n / tv, m / tl
        records.append(
            {"case": name, "vectorised_per_s": rv, "loop_per_s": rl, "speedup": rv / rl, "n": n, "loop_n": m}
        )

    # 1. step-to-step map
    record(
        "step_to_step",
        lambda: step_to_step(p, x, v, lengths),
        lambda: [step_to_step(p, float(x[i]), float(v[i]), float(lengths[i])) for i in range(m)],
        lambda a, b: bool(np.allclose(a[0][:m], [float(r[0]) for r in b], atol=1e-14)),
    )
    # 2. P1 orbits
    record(
        "p1_orbit",
        lambda: p1_boundary_arrays(p, vd),
        lambda: [p1_orbit(p, float(vd[i])) for i in range(m)],
        lambda a, b: bool(np.allclose(a["x_pre"][:m], [o.states.x_pre for o in b], atol=1e-14)),
    )
    # 3. P2 orbits
    record(
        "p2_orbit",
        lambda: p2_boundary_arrays(p, vd, xl),
        lambda: [p2_orbit(p, float(vd[i]), float(xl[i])) for i in range(m)],
        lambda a, b: bool(np.allclose(a["right_x_pre"][:m], [o.right.x_pre for o in b], atol=1e-14)),
    )

    # 4. closed loop: step length from the seed law, then the step-to-step map
    def closed_vec() -> Any:
        return step_to_step(p, x, v, ctrl.step_length(x, v))

    def closed_loop() -> Any:
        out = []
        for i in range(m):
            xi, vi = float(x[i]), float(v[i])
            out.append(step_to_step(p, xi, vi, float(ctrl.step_length(xi, vi))))
        return out

    record(
        "closed_loop_step",
        closed_vec,
        closed_loop,
        lambda a, b: bool(np.allclose(a[1][:m], [float(r[1]) for r in b], atol=1e-14)),
    )
    return records


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--n", type=int, default=200_000, help="batch size of the vectorised calls")
    ap.add_argument("--loop-n", type=int, default=5_000, help="items timed in the Python loop")
    ap.add_argument("--repeat", type=int, default=5, help="repeats (best time is kept)")
    ap.add_argument("--json", action="store_true", help="print the records as JSON")
    args = ap.parse_args(argv)
    records = run_benchmarks(args.n, args.loop_n, args.repeat)
    if args.json:
        print(
            json.dumps({"machine": platform.processor() or platform.machine(), "records": records}, indent=2)
        )
        return 0
    print(f"hlip H-LIP core benchmark (numpy {np.__version__}, batch n = {args.n}, loop n = {args.loop_n})")
    print(f"{'case':<18} {'vectorised [1/s]':>18} {'python loop [1/s]':>18} {'speed-up':>10}")
    for r in records:
        print(
            f"{r['case']:<18} {r['vectorised_per_s']:>18.3e} {r['loop_per_s']:>18.3e} {r['speedup']:>9.0f}x"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
