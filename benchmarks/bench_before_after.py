"""The controller tick before and after a change, side by side: ``bench_cassie.py`` alternately on a
baseline checkout and on this tree (and this tree with each QP solver), ``--repeats`` times each.

    git worktree add /tmp/arch-before 245f629
    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_before_after.py \\
        --before /tmp/arch-before [--repeats 3] [--duration 3] [--velocity 0.2 0] \\
        [--solvers active-set,proxqp]

Each run is a fresh process (``python BENCH --json``, pinned to one core by the benchmark) with
``PYTHONPATH`` set to the checkout's ``src``; BENCH is this tree's ``bench_cassie.py`` for both (one
definition of every figure; it uses only APIs the baseline has), or the baseline's own with
``--own-bench``; several ``--before`` checkouts are each a variant; the runs alternate (before,
after, after+osqp, before, ...) so that a change of machine load hits all of them alike. Prints,
per variant, the controller tick median / p99 over the runs (min-max of the medians), the backend
step, the ratio tick / step (load-independent), the real-time factor and, per run, the thread CPU
times of the tick and of ``mj_step`` alone with their ratios (median, p99 over the median, p99 over
``mj_step``'s own p99; robust to preemption) and the 1-minute
load average at the run's end; ``--json`` prints all runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent


def _run(root: Path, bench: Path, args: list[str]) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(root / "src"))
    out = subprocess.run(
        [sys.executable, str(bench), "--json", *args], env=env, cwd=root, capture_output=True, text=True
    )
    if out.returncode != 0:
        raise SystemExit(f"{bench} failed in {root}:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--before",
        type=Path,
        nargs="+",
        required=True,
        help="a checkout of the baseline commit (several: each is a variant, named by its folder)",
    )
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--duration", type=float, default=3.0)
    p.add_argument("--velocity", type=float, nargs=2, default=(0.2, 0.0))
    p.add_argument("--solvers", default="active-set,proxqp", help="solvers of this tree (comma separated)")
    p.add_argument("--json", action="store_true")
    p.add_argument(
        "--own-bench",
        action="store_true",
        help="run the baseline's own bench_cassie.py (default: this tree's, on the baseline's src)",
    )
    a = p.parse_args(argv)
    common = ["--duration", str(a.duration), "--velocity", *map(str, a.velocity)]
    after_root = HERE.parent
    variants: list[tuple[str, Path, Path, list[str]]] = [
        (
            "before" if len(a.before) == 1 else f"before ({b.name})",
            b,
            (b / "benchmarks" if a.own_bench else HERE) / "bench_cassie.py",
            common,
        )
        for b in a.before
    ]
    for s in a.solvers.split(","):
        variants.append((f"after ({s})", after_root, HERE / "bench_cassie.py", [*common, "--solver", s]))
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name, *_ in variants}
    for rep in range(a.repeats):
        for name, root, bench, args in variants:
            r = _run(root, bench, args)
            runs[name].append(r)
            sys.stderr.write(
                f"repeat {rep + 1}: {name}: tick median {r['controller']['median_us']:.0f} us, "
                f"load {r.get('load_average_1min', float('nan')):.2f}\n"
            )
    if a.json:
        json.dump(runs, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(
        f"{'variant':16s} tick median [us] (runs)      p99 [us]   step [us]  tick/step  RTF"
        "  tick/mj_step alone  CPU: tick [us], mj_step alone [us], median ratio, p99 ratio, p99/p99"
    )
    for name, rs in runs.items():
        med = [r["controller"]["median_us"] for r in rs]
        p99 = [r["controller"]["p99_us"] for r in rs]
        stp = [r["mj_step"]["median_us"] for r in rs]
        ratio = [r["ratio_median_tick_over_mj_step"] for r in rs]
        rtf = [r["realtime_factor"] for r in rs]
        runs_txt = ", ".join(f"{m:.0f}" for m in med)
        cpu = "; ".join(
            f"{r['controller_cpu']['median_us']:.0f}, {r['mj_step_only_cpu']['median_us']:.1f}, "
            f"{r['ratio_median_tick_over_mj_step_only_cpu']:.2f}, "
            f"{r['ratio_p99_tick_over_mj_step_only_cpu']:.2f}, "
            f"{r['ratio_p99_tick_over_p99_mj_step_only_cpu']:.2f}"
            for r in rs
        )
        print(
            f"{name:16s} {sorted(med)[len(med) // 2]:6.0f} ({runs_txt:18s})  {max(p99):7.0f}   "
            f"{sorted(stp)[len(stp) // 2]:7.1f}   {sorted(ratio)[len(ratio) // 2]:6.1f}   "
            f"{sorted(rtf)[len(rtf) // 2]:.2f}  "
            + ", ".join(f"{r['ratio_median_tick_over_mj_step_only']:.2f}" for r in rs if "mj_step_only" in r)
            + f"  [{cpu}]  load "
            + ", ".join(f"{r.get('load_average_1min', float('nan')):.1f}" for r in rs)
        )
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
