"""The command envelope of the Cassie controller, run through the sweep runner: figure ``envelope``.

Every composition sPx-cPy (sagittal and coronal orbit, 4 panels) walks ``duration`` s with a command
(vx, vy) [m/s] from ``command_time``: the 11 commands of :data:`ENVELOPE_VELOCITIES` (forward
-0.6 ... +1.0 m/s, lateral -0.3 ... +0.3 m/s, diagonals with |vx| <= 0.6 and |vy| <= 0.2), 44 walks
of 10 s. Each walk is one case of a sweep (:func:`envelope_spec`, the same grid as
``studies/envelope.toml``; a test checks that the two agree), judged by
:class:`hlip.sweep.runner.WalkRunner`: ``"fall"``, ``"miss"`` (stayed up, final velocity over the
last 2 s off the command by more than max(0.05 m/s, 15 %) on an axis) or ``"pass"``.

:func:`make_envelope` runs the cases on a :class:`~hlip.sweep.executor.ProcessPool` (one worker
per core) through :func:`hlip.sweep.run.run_sweep` with ``resume``: the rows are cached in
``OUT/sweeps/envelope-<hlip version>[-quick]/results.jsonl`` by config hash, so a rerun runs only
the cases not yet recorded (none: it only redraws). The figure is the sweep report's pass map
(:func:`hlip.sweep.report.pass_map_figure`): per composition the commanded velocities as markers
coloured by status and an arrow to the achieved final velocity (none for falls). Data:
``envelope.csv``, one row per case.

``quick`` (tests): one command (0.3, 0) m/s per composition, 2.5 s walks (command at 1 s): four
cheap cases, whose statuses mean little (the final-velocity window covers the start).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from hlip.sweep.executor import Executor, ProcessPool
from hlip.sweep.report import pass_map_figure
from hlip.sweep.results import read_rows, results_path
from hlip.sweep.run import run_sweep
from hlip.sweep.spec import SweepSpec, parse_spec

__all__ = [
    "ENVELOPE_VELOCITIES",
    "FIGURES",
    "QUICK_VELOCITIES",
    "envelope_source",
    "envelope_spec",
    "make_envelope",
    "run_envelope",
]

# (vx, vy) [m/s]: forward and backward, lateral (a mirror pair), diagonals
ENVELOPE_VELOCITIES: tuple[tuple[float, float], ...] = (
    (-0.6, 0.0),
    (-0.3, 0.0),
    (0.3, 0.0),
    (0.6, 0.0),
    (1.0, 0.0),
    (0.0, -0.3),
    (0.0, 0.3),
    (0.6, 0.2),
    (0.6, -0.2),
    (-0.6, 0.2),
    (-0.6, -0.2),
)
QUICK_VELOCITIES: tuple[tuple[float, float], ...] = ((0.3, 0.0),)
_ORBITS = ["p1", "p2"]


def envelope_source(*, quick: bool = False) -> dict[str, Any]:
    """The envelope spec as the table :func:`hlip.sweep.spec.parse_spec` reads (the content of
    ``studies/envelope.toml`` for the full grid): 10 s walks, command at 3.5 s, per-case timeout
    600 s; quick: 2.5 s walks, command at 1 s."""
    velocities = QUICK_VELOCITIES if quick else ENVELOPE_VELOCITIES
    return {
        "name": "envelope-quick" if quick else "envelope",
        "timeout_s": 600.0,
        "base": {"duration": 2.5, "command_time": 1.0} if quick else {"duration": 10.0, "command_time": 3.5},
        "axes": {"sagittal": list(_ORBITS), "coronal": list(_ORBITS)},
        "cases": [{"velocity": [vx, vy]} for vx, vy in velocities],
    }


def envelope_spec(*, quick: bool = False) -> SweepSpec:
    """:func:`envelope_source` parsed and resolved (44 cases; quick: 4)."""
    return parse_spec(envelope_source(quick=quick), where="envelope" + ("-quick" if quick else ""))


def run_envelope(
    out_dir: Path, *, quick: bool = False, executor: Executor | None = None
) -> list[dict[str, Any]]:
    """Run (or resume) the envelope sweep in ``out_dir`` on ``executor`` (default: a process pool
    of one worker per core, closed afterwards; a given executor is left open); the rows of the
    spec's cases, in case order."""
    spec = envelope_spec(quick=quick)
    rows = read_rows(out_dir)
    if {c.hash for c in spec.cases} - {r["hash"] for r in rows}:
        with nullcontext(executor) if executor is not None else ProcessPool() as ex:
            run_sweep(spec, out_dir, ex, resume=True, progress=False)
        rows = read_rows(out_dir)
    by_hash = {r["hash"]: r for r in rows}
    return [by_hash[c.hash] for c in spec.cases if c.hash in by_hash]


def _csv_row(row: Mapping[str, Any]) -> list[object]:
    s = row.get("summary", {})
    final = s.get("final_velocity") or [float("nan")] * 2
    err = s.get("velocity_error") or [float("nan")] * 2
    vx, vy = row["axes"]["velocity"]
    return [
        row["case"],
        row["axes"]["sagittal"],
        row["axes"]["coronal"],
        float(vx),
        float(vy),
        row["status"],
        float(final[0]),
        float(final[1]),
        float(err[0]),
        float(err[1]),
        float(row["wall_s"]),
        row["hash"],
    ]


def make_envelope(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Command envelope: commanded vs achieved velocity per composition, falls and misses marked.

    Writes ``envelope.png`` (pass map, 4 panels) and ``envelope.csv``; the sweep's rows stay in
    ``sweeps/envelope-<version>[-quick]/results.jsonl`` (the cache of a rerun)."""
    from hlip import __version__
    from hlip.experiments.output import save_png, write_csv

    sweep_dir = out_dir / "sweeps" / f"envelope-{__version__}{'-quick' if quick else ''}"
    rows = run_envelope(sweep_dir, quick=quick)
    counts = {s: sum(r["status"] == s for r in rows) for s in ("pass", "miss", "fall", "error", "timeout")}
    title = (
        f"Command envelope{' (quick)' if quick else ''}: commanded (markers) -> achieved final velocity "
        f"(arrows) [m/s]; " + ", ".join(f"{k} {v}" for k, v in counts.items() if v)
    )
    fig = pass_map_figure(rows, title=title)
    for ax in fig.axes:
        ax.set_xlabel("vx command [m/s]")
        ax.set_ylabel("vy command [m/s]")
    png = save_png(fig, out_dir, "envelope", quick)
    header = [
        "case",
        "sagittal",
        "coronal",
        "vx_cmd_m_s",
        "vy_cmd_m_s",
        "status",
        "vx_final_m_s",
        "vy_final_m_s",
        "vx_error_m_s",
        "vy_error_m_s",
        "wall_s",
        "config_hash",
    ]
    csv = write_csv(out_dir, "envelope", header, [_csv_row(r) for r in rows])
    return [png, csv, results_path(sweep_dir)]


FIGURES: dict[str, Callable[..., list[Path]]] = {"envelope": make_envelope}
