"""Cached walking runs for the Cassie figures and studies: run (or reuse) one log per config.

A log saved under ``log_dir/<name>.npz`` (+ ``.json``, ``.key``) is reused when its key
(:func:`run_key`: the config tree's :func:`hlip.config.config_hash` and the package version) matches;
the runs go through a process pool (``spawn``).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hlip.config import config_hash, from_dict, to_dict
from hlip.interrupts import completed, submit_all, worker_pool
from hlip.sim.walk import WalkConfig, WalkLog, run_walk

__all__ = ["WORKERS", "run_key", "run_logs", "walk_ended_early"]

WORKERS = 2


def run_key(config: WalkConfig) -> str:
    """Cache key of a run: ``<config_hash>-<hlip version>`` (bump the version, or delete the logs,
    when a code change must invalidate cached runs)."""
    from hlip import __version__

    return f"{config_hash(config)}-{__version__}"


def _walk_to_file(config_json: dict[str, Any], path: str) -> str:
    """Process-pool worker: run one walk and save its log to ``path`` (.npz + .json, and the
    run key in ``.key``)."""
    config = from_dict(WalkConfig, config_json)
    log = run_walk(config)
    out = log.save(path)
    out.with_suffix(".key").write_text(run_key(config))
    return str(out)


def _cached(path: Path, config: WalkConfig) -> WalkLog | None:
    key = path.with_suffix(".key")
    if not (path.is_file() and path.with_suffix(".json").is_file() and key.is_file()):
        return None
    if key.read_text().strip() != run_key(config):
        return None
    return WalkLog.load(path)


def run_logs(
    configs: dict[str, WalkConfig],
    log_dir: Path,
    *,
    workers: int = WORKERS,
    progress: Callable[[str], None] | None = None,
) -> dict[str, WalkLog]:
    """Run (or load from ``log_dir``) one walk per config, ``workers`` processes in parallel.

    A log is reused when ``log_dir/<name>.npz`` exists with the same :func:`run_key`.
    """
    log_dir.mkdir(parents=True, exist_ok=True)
    logs: dict[str, WalkLog] = {}
    todo: dict[str, WalkConfig] = {}
    for name, cfg in configs.items():
        cached = _cached(log_dir / f"{name}.npz", cfg)
        if cached is not None:
            logs[name] = cached
        else:
            todo[name] = cfg
    if todo:
        ctx = multiprocessing.get_context("spawn")
        with worker_pool(min(workers, len(todo)), mp_context=ctx) as pool:  # killed on Ctrl-C
            names = list(todo)
            submitted = submit_all(
                pool, _walk_to_file, [(to_dict(todo[n]), str(log_dir / f"{n}.npz")) for n in names]
            )
            futures = dict(zip(submitted, names, strict=True))
            for fut in completed(futures, ordered=False):
                name = futures[fut]
                logs[name] = WalkLog.load(fut.result())
                if progress is not None:
                    progress(f"{name}: simulated ({logs[name].wall_s:.0f} s wall)")
    return {name: logs[name] for name in configs}


def walk_ended_early(log: WalkLog) -> bool:
    """Whether the run fell: pelvis below the fall height, or the log stops before ``duration``
    (``run_walk`` ends a run at a fall)."""
    if log.fell() or log.t.size == 0:
        return True
    return bool(log.t[-1] < log.config.duration - 10 * (log.t[1] - log.t[0] if log.t.size > 1 else 0.0))
