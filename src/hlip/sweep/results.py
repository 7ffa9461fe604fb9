"""The results file of a sweep: ``DIR/results.jsonl``, one JSON object per finished case.

Each row is written with one ``write``, then flushed and ``fsync``-ed before the next case is
recorded, so a sweep killed at any moment (Ctrl-C, SIGKILL, power loss after the fsync) keeps every
recorded row; at worst the last line is cut short. :func:`read_rows` skips such a torn last line,
and :class:`ResultsWriter` cuts it off before appending, so the file stays valid JSON lines.

A row: ``hash`` (:func:`hlip.config.config_hash` of the case's config), ``case`` (its index in the
spec), ``axes`` (the varied values), ``status`` (:data:`hlip.sweep.runner.STATUSES`), ``summary``
(the kept summary keys), ``wall_s`` (the case's run time in its worker [s]), ``latency_s`` (from
dispatch to result in the driver [s]), ``error`` (None or one line), ``worker`` (host:pid),
``config`` (the resolved config tree) and ``spec`` (the spec's name).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import TracebackType
from typing import Any

__all__ = ["RESULTS_NAME", "ResultsWriter", "read_rows", "results_path"]

RESULTS_NAME = "results.jsonl"


def results_path(out_dir: str | Path) -> Path:
    """``DIR/results.jsonl``."""
    return Path(out_dir) / RESULTS_NAME


def read_rows(out_dir: str | Path) -> list[dict[str, Any]]:
    """Every complete row of ``DIR/results.jsonl`` (none when the file is absent); a torn line
    (a write cut short by a kill) is skipped."""
    path = results_path(out_dir)
    if not path.exists():
        return []
    rows = []
    with path.open("rb") as fh:
        for line in fh:
            if not line.endswith(b"\n"):
                break  # the last line, cut short
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and "hash" in row:
                rows.append(row)
    return rows


class ResultsWriter:
    """Appends rows to ``DIR/results.jsonl`` durably (one write + flush + fsync per row)."""

    def __init__(self, out_dir: str | Path) -> None:
        self.path = results_path(out_dir)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._repair()
        self._fh = self.path.open("ab")

    def _repair(self) -> None:
        """Cut a torn last line (no trailing newline) so the next row starts on its own line."""
        if not self.path.exists():
            return
        with self.path.open("r+b") as fh:
            data = fh.read()
            if data and not data.endswith(b"\n"):
                fh.truncate(data.rfind(b"\n") + 1)

    def append(self, row: dict[str, Any]) -> None:
        """Write ``row`` as one line and make it durable before returning."""
        line = json.dumps(row, allow_nan=True).encode() + b"\n"  # key order kept: axes as in the spec
        self._fh.write(line)
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> ResultsWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
