"""``hlip sweep SPEC.toml --out DIR`` (run or resume a sweep) and ``hlip sweep report DIR``.

Run: the spec is loaded and every case resolved first (a bad spec exits 2 with one line before
anything starts), then the cases not yet in DIR run on the local pool (``--jobs N``, default the
cores) or on Ray (``--ray auto`` starts a local instance, ``--ray ADDRESS`` joins a cluster). Progress
with ETA on stderr; ``--verbose`` adds one line per finished case; ``--json`` prints the run's
summary (counts, cases run and skipped, wall time) on stdout. Exit code 0 when every case ran
(whatever its status), 2 for bad input.

Report: the status table (overall and per group, worst cases) of ``DIR/results.jsonl`` and the
pass map ``DIR/pass_map.png`` (``--figure PATH`` elsewhere); ``--json`` prints the table's data.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from hlip.apps.cli_common import emit, positive_float
from hlip.errors import InvalidParameter

__all__ = ["register"]

_USAGE = (
    "hlip sweep SPEC.toml --out DIR [--jobs N] [--ray auto|ADDRESS] [--resume] [--timeout S] [--json] "
    "[--verbose] [--dry-run]\n       hlip sweep report DIR [--figure PATH] [--json]"
)


def _jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be an integer >= 1") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be an integer >= 1")
    return value


def _verbose_line(row: dict[str, Any], done: int, total: int) -> str:
    axes = " ".join(f"{k}={v}" for k, v in row["axes"].items())
    s = row["summary"]
    detail = row["error"] or (f"final velocity {s['final_velocity']}" if "final_velocity" in s else "")
    return f"[{done}/{total}] case {row['case']} {axes} -> {row['status']} ({row['wall_s']:.1f} s) {detail}"


def _cmd_run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from hlip.sweep.executor import Executor, ProcessPool
    from hlip.sweep.run import check_out_dir, run_sweep
    from hlip.sweep.spec import load_spec

    spec = load_spec(args.spec)
    if args.out is None and not args.dry_run:
        raise InvalidParameter("--out", None, "the results directory of the sweep (--out DIR)")
    if args.timeout is not None:
        spec = dataclasses.replace(spec, timeout_s=args.timeout)
    if args.dry_run:
        cases = [{"case": c.index, "hash": c.hash, "axes": c.axes} for c in spec.cases]
        emit(
            {"name": spec.name, "n_cases": len(cases), "cases": cases},
            args.json,
            lambda: (
                f"{spec.name}: {len(cases)} cases, all valid\n"
                + "\n".join(f"{c['case']:>4} {c['hash']} {c['axes']}" for c in cases)
            ),
        )
        return 0
    check_out_dir(args.out, args.resume)
    executor: Executor
    if args.ray is not None:
        from hlip.sweep.ray_backend import RayExecutor

        executor = RayExecutor(args.ray, jobs=args.jobs)
    else:
        executor = ProcessPool(args.jobs)

    def on_row(row: dict[str, Any], done: int, total: int) -> None:
        if args.verbose:
            tqdm.write(_verbose_line(row, done, total), file=sys.stderr)

    with executor:
        outcome = run_sweep(
            spec, args.out, executor, resume=args.resume, progress=not args.no_progress, on_row=on_row
        )
    payload = outcome.to_json()
    emit(
        payload,
        args.json,
        lambda: (
            f"{spec.name}: {outcome.n_run} cases run, {outcome.n_skipped} skipped (already in {args.out}); "
            + ", ".join(f"{k} {v}" for k, v in outcome.counts.items())
            + f"; {outcome.wall_s:.1f} s on {outcome.backend} x{outcome.workers}"
        ),
    )
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from hlip.sweep.report import format_report, latest_per_case, summarize, write_pass_map
    from hlip.sweep.results import read_rows, results_path

    if args.dir is None:
        raise InvalidParameter("DIR", None, "the results directory: hlip sweep report DIR")
    rows = read_rows(args.dir)
    if not rows:
        raise InvalidParameter("DIR", args.dir, f"a sweep directory with results ({results_path(args.dir)})")
    report = summarize(rows)
    figure = write_pass_map(
        latest_per_case(rows), args.figure or Path(args.dir) / "pass_map.png", title=rows[0].get("spec", "")
    )
    report["figure"] = str(figure)
    emit(report, args.json, lambda: format_report(report) + f"\npass map: {figure}")
    return 0


def _cmd(args: argparse.Namespace) -> int:
    if args.spec == "report":
        return _cmd_report(args)
    if args.dir is not None:
        raise InvalidParameter(
            "argument", args.dir, f"absent after SPEC.toml (usage: {_USAGE.splitlines()[0]})"
        )
    return _cmd_run(args)


def register(subparsers: Any) -> None:
    """Add ``hlip sweep``."""
    p = subparsers.add_parser(
        "sweep",
        help="run a grid of walks (local pool or Ray), resumable; 'hlip sweep report DIR' for the table",
        usage=_USAGE,
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
    )
    p.add_argument("spec", metavar="SPEC.toml|report", help="the sweep spec (TOML), or 'report'")
    p.add_argument("dir", nargs="?", default=None, metavar="DIR", help="with 'report': the sweep directory")
    p.add_argument("--out", default=None, metavar="DIR", help="results directory (results.jsonl, spec.json)")
    p.add_argument("--jobs", type=_jobs, default=None, help="cases at once (default: the cores)")
    p.add_argument(
        "--ray",
        default=None,
        metavar="auto|ADDRESS",
        help="run on Ray: 'auto' starts a local instance, ADDRESS joins a cluster (pip install 'hlip[ray]')",
    )
    p.add_argument("--resume", action="store_true", help="skip the cases already recorded in --out")
    p.add_argument("--timeout", type=positive_float, default=None, help="per-case limit [s] (default: spec)")
    p.add_argument("--dry-run", action="store_true", help="validate the spec and list its cases; run nothing")
    p.add_argument("--verbose", action="store_true", help="one line per finished case on stderr")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--figure", default=None, metavar="PATH", help="report: the pass-map PNG")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.set_defaults(func=_cmd)
