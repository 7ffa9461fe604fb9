"""Running a sweep: every case of a spec through an executor, one durable row per finished case.

:func:`run_sweep` skips the cases already recorded in ``DIR`` (with ``resume``; without it a ``DIR``
holding results is refused, so two sweeps never mix by accident), dispatches the rest to the
executor, and appends each row to ``DIR/results.jsonl`` as soon as it arrives
(:class:`~hlip.sweep.results.ResultsWriter`). A case that raises is an ``"error"`` row, one past its
timeout a ``"timeout"`` row, one whose worker died an ``"error"`` row: the sweep always goes on.
``DIR/spec.json`` records the spec as given and the resolved base config.

Progress goes to stderr (tqdm: done/total, rate, ETA); ``on_row`` sees every row (``--verbose``).
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Callable
from contextlib import ExitStack, closing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hlip.config import to_dict
from hlip.errors import ConfigError
from hlip.sweep.executor import Executor, Outcome
from hlip.sweep.results import ResultsWriter, read_rows, results_path
from hlip.sweep.runner import STATUSES, CaseRunner
from hlip.sweep.spec import Case, SweepSpec

__all__ = ["SweepOutcome", "check_out_dir", "execute_case", "make_row", "run_sweep"]


def execute_case(payload: tuple[CaseRunner, Any]) -> dict[str, Any]:
    """Run one case in a worker: ``(runner, config)`` -> status, summary, wall time, error, worker.

    Never raises for a failing case: the exception's type and first line become ``error``."""
    runner, config = payload
    worker = f"{socket.gethostname()}:{os.getpid()}"
    t0 = time.perf_counter()
    try:
        summary = runner(config)
        status, error = runner.status(summary), None
    except Exception as exc:
        text = str(exc).strip().splitlines()
        summary, status, error = {}, "error", f"{type(exc).__name__}: {text[0] if text else ''}".strip()
    return {
        "status": status,
        "summary": summary,
        "wall_s": time.perf_counter() - t0,
        "error": error,
        "worker": worker,
    }


def make_row(spec: SweepSpec, case: Case, outcome: Outcome) -> dict[str, Any]:
    """The results row of ``case`` from its executor outcome (kept summary keys only)."""
    value = outcome.value if isinstance(outcome.value, dict) and outcome.failure is None else {}
    if outcome.failure is not None:
        status = "timeout" if outcome.failure.kind == "timeout" else "error"
        error: str | None = outcome.failure.message
    else:
        status, error = value.get("status", "error"), value.get("error")
    summary = value.get("summary", {})
    return {
        "hash": case.hash,
        "case": case.index,
        "spec": spec.name,
        "axes": case.axes,
        "status": status,
        "summary": {k: summary[k] for k in spec.keep if k in summary},
        "wall_s": value.get("wall_s", outcome.latency_s),
        "latency_s": outcome.latency_s,
        "error": error,
        "worker": value.get("worker"),
        "config": to_dict(case.config),
    }


@dataclass(frozen=True)
class SweepOutcome:
    """What one ``run_sweep`` call did: cases in the spec, skipped as done, run now, the status
    counts of the rows it wrote, and its wall time [s]."""

    out_dir: str
    n_cases: int
    n_skipped: int
    n_run: int
    counts: dict[str, int]
    wall_s: float
    backend: str
    workers: int

    def to_json(self) -> dict[str, Any]:
        return {
            "out_dir": self.out_dir,
            "results": str(results_path(self.out_dir)),
            "n_cases": self.n_cases,
            "n_skipped": self.n_skipped,
            "n_run": self.n_run,
            "counts": self.counts,
            "wall_s": self.wall_s,
            "backend": self.backend,
            "workers": self.workers,
        }


def _write_spec(spec: SweepSpec, out_dir: Path) -> None:
    meta = {"name": spec.name, "n_cases": len(spec.cases), "spec": spec.source, "base": to_dict(spec.base)}
    tmp = out_dir / "spec.json.tmp"
    tmp.write_text(json.dumps(meta, indent=2, sort_keys=True, default=str))
    tmp.replace(out_dir / "spec.json")


def check_out_dir(out_dir: str | Path, resume: bool) -> set[str]:
    """The config hashes already recorded in ``out_dir``; raises :class:`~hlip.errors.ConfigError`
    when there are some and ``resume`` is off."""
    done = {row["hash"] for row in read_rows(out_dir)}
    if done and not resume:
        raise ConfigError(
            "--out",
            str(out_dir),
            "",
            message=f"--out {str(out_dir)!r} already holds {len(done)} sweep results: "
            "pass --resume to continue that sweep, or choose another directory",
        )
    return done


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    executor: Executor,
    *,
    resume: bool = False,
    progress: bool = True,
    on_row: Callable[[dict[str, Any], int, int], None] | None = None,
) -> SweepOutcome:
    """Run the cases of ``spec`` not yet in ``out_dir`` on ``executor``; see the module docstring.

    ``on_row(row, done, total)`` is called after each row is durable."""
    out = Path(out_dir)
    done = check_out_dir(out, resume)
    out.mkdir(parents=True, exist_ok=True)
    _write_spec(spec, out)
    todo = [c for c in spec.cases if c.hash not in done]
    counts = dict.fromkeys(STATUSES, 0)
    t0 = time.perf_counter()
    from tqdm import tqdm

    with (
        ResultsWriter(out) as writer,
        tqdm(total=len(todo), unit="case", file=sys.stderr, disable=not progress, desc=spec.name) as bar,
        ExitStack() as stack,
    ):
        payloads = [(spec.runner, c.config) for c in todo]
        # closing(): on Ctrl-C or any error the executor stops its workers at once
        outcomes = stack.enter_context(
            closing(executor.imap_unordered(execute_case, payloads, spec.timeout_s))
        )
        for n, outcome in enumerate(outcomes, 1):
            row = make_row(spec, todo[outcome.index], outcome)
            writer.append(row)
            counts[row["status"]] = counts.get(row["status"], 0) + 1
            if on_row is not None:
                on_row(row, n, len(todo))
            bar.update(1)
    return SweepOutcome(
        out_dir=str(out),
        n_cases=len(spec.cases),
        n_skipped=len(spec.cases) - len(todo),
        n_run=len(todo),
        counts=counts,
        wall_s=time.perf_counter() - t0,
        backend=executor.name,
        workers=executor.workers,
    )
