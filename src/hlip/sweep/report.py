"""Reports of a sweep's results: status counts (overall and per group), the worst cases, the pass map.

The varied values of a case (its ``axes``) split into *categorical* leaves (strings, booleans:
e.g. the composition's ``sagittal``/``coronal``) and *numeric* leaves (numbers, also inside lists and
tables: ``velocity[0]``, ``pushes[0].force_n[1]``). A *group* is one combination of the categorical
leaves; the pass map draws one panel per group with the first two numeric leaves that vary across
the sweep as x and y (one varying leaf: y = 0; none: x = the case index).

When the two numeric leaves of the map are the commanded velocity (``velocity[0]``, ``velocity[1]``
of a :class:`~hlip.sim.walk.WalkConfig`, both in m/s) and a row's summary has ``final_velocity``
(same units), the panel also carries the achieved velocity of that case (not of falls, whose final
velocity means nothing), drawn as an arrow from the commanded to the achieved point.

A results file can hold several rows of one case: a duplicate (the same config hash twice) or a
rerun after the defaults changed (``--resume`` reruns a case whose resolved config, hence hash, is
new). A case is its spec name plus its varied values (``axes``); the report counts, groups, ranks and
maps only the *latest* row of each case (:func:`latest_per_case`) and says how many it superseded.

Worst cases: ordered by status (error, timeout, fall, miss, pass), then by the largest velocity
error magnitude of the summary when it has ``velocity_error``.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hlip.sweep.runner import STATUSES

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "Panel",
    "format_report",
    "latest_per_case",
    "pass_map_figure",
    "pass_map_panels",
    "summarize",
    "write_pass_map",
]

_SEVERITY = {"error": 0, "timeout": 1, "fall": 2, "miss": 3, "pass": 4}


def _leaves(value: Any, label: str) -> list[tuple[str, Any]]:
    if isinstance(value, Mapping):
        return [leaf for k, v in value.items() for leaf in _leaves(v, f"{label}.{k}")]
    if isinstance(value, list | tuple):
        return [leaf for i, v in enumerate(value) for leaf in _leaves(v, f"{label}[{i}]")]
    return [(label, value)]


def _split(row: Mapping[str, Any]) -> tuple[tuple[str, ...], dict[str, float]]:
    """A row's categorical leaves (as ``key=value`` labels) and numeric leaves."""
    categorical: list[str] = []
    numeric: dict[str, float] = {}
    for key, value in row.get("axes", {}).items():
        for label, leaf in _leaves(value, key):
            if isinstance(leaf, bool) or not isinstance(leaf, int | float):
                categorical.append(f"{label}={leaf}")
            else:
                numeric[label] = float(leaf)
    return tuple(categorical), numeric


def _score(row: Mapping[str, Any]) -> tuple[int, float]:
    err = row.get("summary", {}).get("velocity_error")
    size = math.hypot(*err) if isinstance(err, list) and err else 0.0
    return (_SEVERITY.get(row.get("status", "error"), 0), -size)


def _case_key(row: Mapping[str, Any]) -> str:
    return json.dumps([row.get("spec", ""), row.get("axes", {})], sort_keys=True)


def latest_per_case(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The last row (in file order) of each case (spec name + ``axes``), in the order of those rows."""
    last = {_case_key(r): i for i, r in enumerate(rows)}
    return [rows[i] for i in sorted(last.values())]


def summarize(all_rows: Sequence[Mapping[str, Any]], *, worst: int = 5) -> dict[str, Any]:
    """Counts per status (overall and per group) and the ``worst`` cases, over the latest row of each
    case (:func:`latest_per_case`); ``duplicates`` (rows repeating a config hash) and ``superseded``
    (rows replaced by a later row of the same case, duplicates included) over every row."""
    rows = latest_per_case(all_rows)
    counts = Counter(r.get("status", "error") for r in rows)
    groups: dict[str, Counter[str]] = {}
    for r in rows:
        groups.setdefault(" ".join(_split(r)[0]) or "all", Counter())[r.get("status", "error")] += 1
    hashes = Counter(r["hash"] for r in all_rows)
    ranked = sorted(rows, key=_score)
    return {
        "n_rows": len(all_rows),
        "n_cases": len(rows),
        "duplicates": sum(n - 1 for n in hashes.values()),
        "superseded": len(all_rows) - len(rows),
        "counts": {s: counts.get(s, 0) for s in STATUSES}
        | {s: n for s, n in counts.items() if s not in STATUSES},
        "groups": {g: {s: c.get(s, 0) for s in STATUSES} for g, c in sorted(groups.items())},
        "worst": [
            {
                "case": r.get("case"),
                "hash": r["hash"],
                "axes": r.get("axes", {}),
                "status": r.get("status"),
                "final_velocity": r.get("summary", {}).get("final_velocity"),
                "velocity_error": r.get("summary", {}).get("velocity_error"),
                "error": r.get("error"),
            }
            for r in ranked[:worst]
            if r.get("status") != "pass"
        ],
    }


def _fmt(value: Any) -> str:
    if isinstance(value, list):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def format_report(report: Mapping[str, Any]) -> str:
    """The text table of :func:`summarize`."""
    head = f"{'group':<28}" + "".join(f"{s:>8}" for s in STATUSES)
    lines = [head, "-" * len(head)]
    for group, c in report["groups"].items():
        lines.append(f"{group:<28}" + "".join(f"{c[s]:>8}" for s in STATUSES))
    lines.append("-" * len(head))
    lines.append(f"{'total':<28}" + "".join(f"{report['counts'].get(s, 0):>8}" for s in STATUSES))
    lines.append(
        f"{report['n_cases']} cases, {report['n_rows']} rows, {report['duplicates']} duplicates, "
        f"{report['superseded']} superseded (older rows of a case, not counted)"
    )
    if report["worst"]:
        lines.append("worst cases:")
        for w in report["worst"]:
            axes = " ".join(f"{k}={_fmt(v)}" for k, v in w["axes"].items())
            detail = w["error"] or f"final {_fmt(w['final_velocity'])} error {_fmt(w['velocity_error'])}"
            lines.append(f"  case {w['case']:>3} {w['status']:<7} {axes}: {detail}")
    return "\n".join(lines)


@dataclass(frozen=True)
class Panel:
    """One pass-map panel: a group's cases as ``(x, y, status)`` points and, per point, the
    achieved ``(vx, vy)`` [m/s] or None (see the module docstring)."""

    title: str
    xlabel: str
    ylabel: str
    points: tuple[tuple[float, float, str], ...]
    achieved: tuple[tuple[float, float] | None, ...] = ()


_VELOCITY_AXES = ("velocity[0]", "velocity[1]")


def _achieved(row: Mapping[str, Any]) -> tuple[float, float] | None:
    final = row.get("summary", {}).get("final_velocity")
    if row.get("status") == "fall" or not isinstance(final, list) or len(final) < 2:
        return None
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in final[:2]):
        return None
    return (float(final[0]), float(final[1]))


def pass_map_panels(rows: Sequence[Mapping[str, Any]]) -> list[Panel]:
    """The pass-map data of ``rows`` (see the module docstring)."""
    split = [_split(r) for r in rows]
    labels: list[str] = []
    for _, numeric in split:
        labels.extend(k for k in numeric if k not in labels)
    varying = [k for k in labels if len({num.get(k) for _, num in split}) > 1][:2]
    xlabel = varying[0] if varying else "case"
    ylabel = varying[1] if len(varying) > 1 else ""
    velocity_map = tuple(varying) == _VELOCITY_AXES
    by_group: dict[tuple[str, ...], list[tuple[tuple[float, float, str], tuple[float, float] | None]]] = {}
    for row, (cat, num) in zip(rows, split, strict=True):
        x = num.get(varying[0], math.nan) if varying else float(row.get("case", 0))
        y = num.get(varying[1], math.nan) if len(varying) > 1 else 0.0
        point = (x, y, str(row.get("status", "error")))
        by_group.setdefault(cat, []).append((point, _achieved(row) if velocity_map else None))
    return [
        Panel(
            " ".join(g) or "all",
            xlabel,
            ylabel,
            tuple(p for p, _ in entries),
            tuple(a for _, a in entries) if velocity_map else (),
        )
        for g, entries in sorted(by_group.items())
    ]


def pass_map_figure(rows: Sequence[Mapping[str, Any]], *, title: str = "") -> Figure:
    """The pass map of ``rows``: one subplot per group (:func:`pass_map_panels`, two columns, shared
    axis scales), each drawn by :func:`hlip.plotting.sweep_plots.plot_pass_map`. A matplotlib
    Figure (no pyplot state); the caller saves it."""
    from matplotlib.figure import Figure

    from hlip.plotting.sweep_plots import plot_pass_map

    panels = pass_map_panels(rows)
    ncol = min(len(panels), 2) or 1
    nrow = max(1, math.ceil(len(panels) / ncol))
    fig = Figure(figsize=(5.0 * ncol, 4.0 * nrow), layout="constrained")
    axes = fig.subplots(nrow, ncol, squeeze=False, sharex=True, sharey=True)  # same scale: comparable
    for ax, panel in zip(axes.flat, panels, strict=False):
        plot_pass_map(
            ax,
            panel.points,
            achieved=panel.achieved or None,
            xlabel=panel.xlabel,
            ylabel=panel.ylabel,
            title=panel.title,
        )
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return fig


def write_pass_map(rows: Sequence[Mapping[str, Any]], path: str | Path, *, title: str = "") -> Path:
    """Save :func:`pass_map_figure` of ``rows`` as the PNG ``path``."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    pass_map_figure(rows, title=title).savefig(p, dpi=110)
    return p
