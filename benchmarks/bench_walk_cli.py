"""``hlip cassie walk --json`` before and after a change, alternating in one sitting: its
``realtime_factor`` as users see it, with the thread CPU time of its timed loop beside it.

    git worktree add /tmp/walk-before main
    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_walk_cli.py \\
        --before /tmp/walk-before [--repeats 3] [--json] -- --velocity 0.5 0 [more walk options]

Each run is a fresh process running the CLI (``hlip.cli.main(["cassie", "walk", ..., "--json"])``,
the console script's code path, not pinned) with ``PYTHONPATH`` set to the checkout's ``src``; the
runs alternate (before, after, before, ...) for the defaults and, with ``--truth`` (default on),
for ``--estimator truth --sensors ideal``, so that a change of machine load hits them alike. Per
run: the JSON's ``realtime_factor`` (simulated over the loop's wall time), the loop's thread CPU
time (a timer around ``hlip.sim.walk.run_loop``; CPU real-time factor = simulated time over it,
which does not count the time other jobs preempt the process), the final velocity and the
1-minute load average before the run.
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
# the child: the CLI with a thread-CPU timer around the walk's loop (stderr's last line)
CHILD = """
import sys, time
from hlip.sim import walk
loop = walk.run_loop
cpu = []
def timed(*a, **k):
    c0 = time.thread_time()
    out = loop(*a, **k)
    cpu.append(time.thread_time() - c0)
    return out
walk.run_loop = timed
from hlip.cli import main
rc = main(sys.argv[1:])
sys.stderr.write("\\nLOOP_CPU_S %r\\n" % (cpu[-1] if cpu else float("nan")))
sys.exit(rc)
"""


def _run(root: Path, walk_args: list[str]) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(root / "src"))
    load = os.getloadavg()[0]
    out = subprocess.run(
        [sys.executable, "-c", CHILD, "cassie", "walk", *walk_args, "--json"],
        env=env,
        cwd=root,
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        raise SystemExit(f"hlip cassie walk failed in {root}:\n{out.stderr[-2000:]}")
    d = json.loads(out.stdout)
    cpu = float(out.stderr.rsplit("LOOP_CPU_S", 1)[1].split()[0])
    return {
        "realtime_factor": d["realtime_factor"],
        "realtime_factor_cpu": d["duration_s"] / cpu,
        "loop_cpu_s": cpu,
        "final_velocity": d["final_velocity"],
        "fell": d["fell"],
        "load_average_1min": load,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--before", type=Path, required=True, help="baseline checkout (its src is used)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--no-truth", action="store_true", help="skip the --estimator truth --sensors ideal runs")
    p.add_argument("--json", action="store_true")
    p.add_argument("walk", nargs="*", help="hlip cassie walk options (after --)")
    a = p.parse_args()
    modes = (
        {"defaults": []}
        if a.no_truth
        else {"defaults": [], "truth_ideal": ["--estimator", "truth", "--sensors", "ideal"]}
    )
    trees = {"before": a.before.resolve(), "after": HERE.parent}
    runs: dict[str, dict[str, list[dict[str, Any]]]] = {m: {t: [] for t in trees} for m in modes}
    for _ in range(a.repeats):
        for mode, extra in modes.items():
            for tree, root in trees.items():
                r = _run(root, [*a.walk, *extra])
                runs[mode][tree].append(r)
                if not a.json:
                    print(
                        f"{mode:12s} {tree:6s} load {r['load_average_1min']:5.2f}  realtime_factor "
                        f"{r['realtime_factor']:.2f}  CPU {r['realtime_factor_cpu']:.2f}  final v "
                        f"({r['final_velocity'][0]:+.6f}, {r['final_velocity'][1]:+.6f})",
                        flush=True,
                    )
    if a.json:
        print(json.dumps(runs, indent=2))
        return 0
    for mode, by_tree in runs.items():
        for tree, rs in by_tree.items():
            w = [r["realtime_factor"] for r in rs]
            c = [r["realtime_factor_cpu"] for r in rs]
            rtf, rtf_cpu = f"{min(w):.2f}-{max(w):.2f}", f"{min(c):.2f}-{max(c):.2f}"
            print(f"{mode:12s} {tree:6s} realtime_factor {rtf}  CPU {rtf_cpu}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
