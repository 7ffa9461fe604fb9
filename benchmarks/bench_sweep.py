"""Benchmark of ``hlip sweep``: parallel efficiency of the local pool, Ray overhead per case, resume cost.

Ten walks (sP2-cP2, commands vx = -0.2 ... 0.7 m/s, ``--duration`` s each, default 10) run three times:

1. the local pool with one worker (``T1``, the serial reference, worker start-up included);
2. the local pool with ``--jobs`` workers (default 2; ``T2``): parallel efficiency ``T1 / (jobs T2)``,
   and the pool's utilisation ``sum(case wall) / (jobs T2)`` (how busy the workers were);
3. Ray (a local instance with ``--jobs`` CPUs, when Ray is installed): overhead per case =
   mean(driver latency - the case's wall time in its worker), as a share of the mean case wall time;
   plus the instance's start-up time and the sweep's wall time against the pool's.

The per-case overhead of the pool is reported the same way. Resume cost: ``--resume`` of the finished
10-case sweep (spec load + reading the results + nothing to run), and reading a synthetic
10,000-row results file. The machine may be shared: the load averages (1, 5, 15 min) are recorded
before and after each phase; repeat and report ranges.

On a busy Linux machine with ``sched_autogroup_enabled`` = 1 (recorded), the CPU is shared between
sessions first: the pool's workers all sit in the driver's session and share its slice (two
workers then run each case about twice as slowly as one, and the efficiency tends to 50 %), while
Ray starts its workers in sessions of their own. On an idle machine this does not matter.

Before the phases, one short walk in this process loads the controller's compiled kernels into
numba's on-disk cache (``warm_cache_s``: tens of seconds on a fresh checkout, when they compile), so
that ``T1`` and ``T2`` both start from a warm cache (a compile inside ``T1`` only would inflate the
efficiency). Per worker, the first case carries its start-up (imports, model, kernel loading):
``first_case_extra_s`` = mean wall of each worker's first case minus the mean of the other cases.

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_sweep.py \
        [--duration 10] [--jobs 2] [--repeats 1] [--no-ray] [--json]

``--repeats N`` runs the serial and the parallel phase N times, alternating which goes first, and
reports the efficiency of each pair and their range (``parallel_efficiency`` is the median). With
``--json`` the progress lines go to stderr and stdout carries only the JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hlip.sweep import ProcessPool, load_spec, parse_spec, read_rows, results_path, run_sweep
from hlip.sweep.executor import WORKER_THREAD_ENV, Executor
from hlip.sweep.ray_backend import RayExecutor, ray_available


def _spec(duration: float) -> dict[str, Any]:
    return {
        "name": "bench",
        "base": {"duration": duration, "command_time": min(3.5, duration / 2)},
        "cases": [{"velocity": [round(-0.2 + 0.1 * i, 3), 0.0]} for i in range(10)],
    }


def _load() -> float:
    return os.getloadavg()[0]


def _loads() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _autogroup() -> str | None:
    """``/proc/sys/kernel/sched_autogroup_enabled`` ("1": the CPU is shared per session first, so on
    a busy machine the pool's workers, all in the driver's session, share one session's slice; Ray's
    workers run in sessions of their own). None when absent (not Linux)."""
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        return None


def _first_case_extra(rows: list[dict[str, Any]]) -> float | None:
    """Mean wall of each worker's first case minus the mean wall of the others [s] (None: too few)."""
    first: dict[str, float] = {}
    rest: list[float] = []
    for r in rows:  # file order = completion order
        if r["worker"] not in first:
            first[r["worker"]] = r["wall_s"]
        else:
            rest.append(r["wall_s"])
    if not first or not rest:
        return None
    return statistics.fmean(first.values()) - statistics.fmean(rest)


def _phase(name: str, executor: Executor, spec: Any, out: Path) -> dict[str, Any]:
    load0 = _load()
    loads0 = _loads()
    t0 = time.perf_counter()
    with executor:
        outcome = run_sweep(spec, out, executor, progress=False)
    wall = time.perf_counter() - t0
    rows = read_rows(out)
    case_wall = [r["wall_s"] for r in rows]
    overhead = [r["latency_s"] - r["wall_s"] for r in rows]
    result = {
        "phase": name,
        "workers": executor.workers,
        "sweep_wall_s": wall,
        "case_wall_s_mean": statistics.fmean(case_wall),
        "case_wall_s_sum": sum(case_wall),
        "overhead_per_case_s": statistics.fmean(overhead),
        "overhead_share": statistics.fmean(overhead) / statistics.fmean(case_wall),
        "statuses": outcome.counts,
        "first_case_extra_s": _first_case_extra(rows),
        "load_before": load0,
        "load_after": _load(),
        "loadavg_1_5_15_before": loads0,
        "loadavg_1_5_15_after": _loads(),
    }
    print(
        f"{name:<5} x{executor.workers}: sweep {wall:6.1f} s, "
        f"case wall mean {result['case_wall_s_mean']:5.1f} s, "
        f"overhead/case {result['overhead_per_case_s']:5.2f} s ({100 * result['overhead_share']:4.1f} %), "
        f"load {load0:.1f} -> {result['load_after']:.1f}",
        flush=True,
    )
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time per walk [s]")
    ap.add_argument("--jobs", type=int, default=2, help="workers of the parallel phases")
    ap.add_argument("--repeats", type=int, default=1, help="serial/parallel pairs, alternating order")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray phase")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON at the end")
    args = ap.parse_args()
    json_out = sys.stdout
    if args.json:
        sys.stdout = sys.stderr  # the progress lines; stdout carries only the JSON

    spec = parse_spec(_spec(args.duration), where="bench")
    from hlip import __version__
    from hlip.sim.walk import WalkConfig, run_walk

    t0 = time.perf_counter()
    run_walk(WalkConfig(duration=0.01))
    results: dict[str, Any] = {
        "hlip_version": __version__,
        "duration_s": args.duration,
        "n_cases": len(spec.cases),
        "jobs": args.jobs,
        "cpus": os.cpu_count(),
        "cpus_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "worker_thread_env": WORKER_THREAD_ENV,
        "warm_cache_s": time.perf_counter() - t0,
        "sched_autogroup_enabled": _autogroup(),
        "loadavg_1_5_15_start": _loads(),
    }
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        root = Path(tmp)
        pairs = []
        for k in range(max(1, args.repeats)):
            order = ("serial", "parallel") if k % 2 == 0 else ("parallel", "serial")
            got = {}
            for which in order:
                executor = ProcessPool(1) if which == "serial" else ProcessPool(args.jobs)
                got[which] = _phase("pool", executor, spec, root / f"{which}{k}")
            serial, parallel = got["serial"], got["parallel"]
            eff = serial["sweep_wall_s"] / (args.jobs * parallel["sweep_wall_s"])
            util = parallel["case_wall_s_sum"] / (args.jobs * parallel["sweep_wall_s"])
            pairs.append({"order": list(order), "efficiency": eff, "utilisation": util})
            print(
                f"[{k + 1}] parallel efficiency T1 / ({args.jobs} T{args.jobs}) = {100 * eff:.1f} %, "
                f"pool utilisation = {100 * util:.1f} % ({' then '.join(order)})",
                flush=True,
            )
        results["pool_1"], results["pool_n"] = serial, parallel  # the last pair's phases
        results["pairs"] = pairs
        results["parallel_efficiency"] = statistics.median(p["efficiency"] for p in pairs)
        results["parallel_efficiency_range"] = [
            min(p["efficiency"] for p in pairs),
            max(p["efficiency"] for p in pairs),
        ]
        results["pool_utilisation"] = statistics.median(p["utilisation"] for p in pairs)
        if not args.no_ray and ray_available():
            t0 = time.perf_counter()
            ray_exec = RayExecutor("auto", jobs=args.jobs)
            startup = time.perf_counter() - t0
            ray_res = _phase("ray", ray_exec, spec, root / "ray")
            ray_res["startup_s"] = startup
            ray_res["extra_wall_per_case_s"] = (ray_res["sweep_wall_s"] - parallel["sweep_wall_s"]) / len(
                spec.cases
            )
            results["ray"] = ray_res
            print(
                f"ray start-up {startup:.1f} s; sweep wall vs pool: "
                f"{ray_res['extra_wall_per_case_s']:+.2f} s per case",
                flush=True,
            )

        spec_path = root / "bench.toml"
        spec_path.write_text(
            f"name = 'bench'\n[base]\nduration = {args.duration}\n"
            f"command_time = {min(3.5, args.duration / 2)}\n"
            + "".join(f"[[cases]]\nvelocity = [{round(-0.2 + 0.1 * i, 3)}, 0.0]\n" for i in range(10))
        )
        t0 = time.perf_counter()
        again = run_sweep(
            load_spec(spec_path), root / "parallel0", ProcessPool(args.jobs), resume=True, progress=False
        )
        resume_s = time.perf_counter() - t0
        assert again.n_run == 0, "the resumed sweep must have nothing left to run"
        big = root / "big"
        big.mkdir()
        row = read_rows(root / "parallel0")[0]
        with results_path(big).open("w") as fh:  # written at once: the cost measured is the reading
            fh.writelines(json.dumps({**row, "hash": f"{i:016x}"}) + "\n" for i in range(10_000))
        t0 = time.perf_counter()
        n = len(read_rows(big))
        read_s = time.perf_counter() - t0
        results["resume_10_done_s"] = resume_s
        results["read_10000_rows_s"] = read_s
        print(
            f"resume of the finished 10-case sweep: {1e3 * resume_s:.1f} ms; "
            f"reading {n} rows: {read_s:.2f} s",
            flush=True,
        )
    results["loadavg_1_5_15_end"] = _loads()
    summary = {
        "parallel_efficiency": results["parallel_efficiency"],
        "parallel_efficiency_range": results["parallel_efficiency_range"],
        "pool_utilisation": results["pool_utilisation"],
        "pool_overhead_per_case_s": parallel["overhead_per_case_s"],
        "pool_overhead_share": parallel["overhead_share"],
        "ray_overhead_per_case_s": results["ray"]["overhead_per_case_s"] if "ray" in results else None,
        "ray_overhead_share": results["ray"]["overhead_share"] if "ray" in results else None,
        "ray_startup_s": results["ray"]["startup_s"] if "ray" in results else None,
        "resume_10_done_s": results["resume_10_done_s"],
        "read_10000_rows_s": results["read_10000_rows_s"],
        "loadavg_1_5_15_start": results["loadavg_1_5_15_start"],
        "loadavg_1_5_15_end": results["loadavg_1_5_15_end"],
        "sched_autogroup_enabled": results["sched_autogroup_enabled"],
    }
    results = {"summary": summary, **results}
    if args.json:
        print(json.dumps(results, indent=2), file=json_out)


if __name__ == "__main__":
    main()
