"""Figure ``envelope``: the envelope grid (code = studies/envelope.toml), drawn from sweep rows that
are cached by config hash (a rerun runs nothing), and the quick figure end to end on the pool."""

from __future__ import annotations

import csv
import json
from collections.abc import Callable, Generator, Sequence
from pathlib import Path
from typing import Any

import pytest

from hlip import __version__
from hlip.config import load_toml, to_dict
from hlip.experiments import envelope as env
from hlip.experiments import figure_registry
from hlip.sweep import Executor, Outcome, ResultsWriter, load_spec, read_rows
from hlip.sweep.report import pass_map_panels

ROOT = Path(__file__).resolve().parents[1]


class _NoRun(Executor):
    """An executor that must not be used (the cache holds every case)."""

    name = "no-run"

    @property
    def workers(self) -> int:
        return 1

    def imap_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any], timeout_s: float | None
    ) -> Generator[Outcome, None, None]:
        raise AssertionError(f"asked to run {len(items)} cases")
        yield  # pragma: no cover


def test_envelope_grid_in_code_equals_the_study_file() -> None:
    """The package's grid and studies/envelope.toml resolve to the same cases (hashes, axes) and
    settings; the file's content is exactly envelope_source()."""
    code = env.envelope_spec()
    study = load_spec(ROOT / "studies" / "envelope.toml")
    assert len(code.cases) == 44
    assert [c.hash for c in code.cases] == [c.hash for c in study.cases]
    assert [c.axes for c in code.cases] == [c.axes for c in study.cases]
    assert (code.name, code.timeout_s, code.keep, code.runner_name) == (
        study.name,
        study.timeout_s,
        study.keep,
        study.runner_name,
    )
    assert load_toml(ROOT / "studies" / "envelope.toml") == env.envelope_source()
    quick = env.envelope_spec(quick=True)
    assert len(quick.cases) == 4 and {c.hash for c in quick.cases}.isdisjoint(c.hash for c in code.cases)


def test_registered() -> None:
    assert figure_registry()["envelope"] is env.make_envelope


def _fake_rows(spec: Any) -> list[dict[str, Any]]:
    """Rows for every case of ``spec``: case 0 falls, case 1 misses, the others pass."""
    rows = []
    for c in spec.cases:
        vx, vy = c.config.velocity
        status = "fall" if c.index == 0 else "miss" if c.index == 1 else "pass"
        final = [vx - 0.2, vy] if status == "miss" else [vx + 0.01, vy - 0.01]
        rows.append(
            {
                "hash": c.hash,
                "case": c.index,
                "spec": spec.name,
                "axes": c.axes,
                "status": status,
                "summary": {
                    "final_velocity": final,
                    "velocity_error": [f - v for f, v in zip(final, (vx, vy), strict=True)],
                },
                "wall_s": 1.5,
                "latency_s": 1.6,
                "error": None,
                "worker": "test:0",
                "config": to_dict(c.config),
            }
        )
    return rows


def test_figure_from_cached_rows_runs_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """With every case in the cache, make_envelope only draws: PNG + CSV with one row per case in
    case order, statuses and final velocities from the rows; the pass map has 4 panels with arrows
    for every case but the fall."""
    spec = env.envelope_spec()
    cache = tmp_path / "sweeps" / f"envelope-{__version__}"
    rows = _fake_rows(spec)
    with ResultsWriter(cache) as w:
        for r in reversed(rows):  # completion order differs from case order
            w.append(r)
    monkeypatch.setattr(env, "ProcessPool", lambda *a, **k: _NoRun())
    paths = env.make_envelope(tmp_path)
    assert [p.name for p in paths] == ["envelope.png", "envelope.csv", "results.jsonl"]
    assert paths[0].stat().st_size > 10_000
    with paths[1].open() as fh:
        table = list(csv.DictReader(fh))
    assert [int(r["case"]) for r in table] == list(range(44))
    assert [r["status"] for r in table[:3]] == ["fall", "miss", "pass"]
    assert float(table[1]["vx_final_m_s"]) == pytest.approx(float(table[1]["vx_cmd_m_s"]) - 0.2)
    assert float(table[1]["vx_error_m_s"]) == pytest.approx(-0.2)
    assert len(read_rows(cache)) == 44  # nothing appended
    panels = pass_map_panels(rows)
    assert len(panels) == 4 and all(len(p.points) == 11 for p in panels)
    achieved = [a for p in panels for a in p.achieved]
    assert sum(a is None for a in achieved) == 1  # the fall has no arrow


def test_partial_cache_runs_only_the_missing_cases(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """run_envelope resumes: the executor gets exactly the cases not in the folder."""
    spec = env.envelope_spec(quick=True)
    rows = _fake_rows(spec)
    with ResultsWriter(tmp_path) as w:
        for r in rows[1:]:
            w.append(r)
    seen: list[Any] = []

    class _Record(_NoRun):
        def imap_unordered(
            self, fn: Callable[[Any], Any], items: Sequence[Any], timeout_s: float | None
        ) -> Generator[Outcome, None, None]:
            seen.extend(items)
            for i, item in enumerate(items):
                yield Outcome(i, fn(item), None, 0.0)

    class _Runner:
        """Stands in for the walk runner of the one missing case."""

        def __call__(self, config: Any) -> dict[str, Any]:
            return {"final_velocity": [0.3, 0.0], "velocity_error": [0.0, 0.0], "fell": False}

        def status(self, summary: Any) -> str:
            return "pass"

    real = env.envelope_spec

    def spec_with_fake_runner(*, quick: bool = False) -> Any:
        import dataclasses

        return dataclasses.replace(real(quick=quick), runner=_Runner())

    monkeypatch.setattr(env, "envelope_spec", spec_with_fake_runner)
    out = env.run_envelope(tmp_path, quick=True, executor=_Record())
    assert [item[1] for item in seen] == [spec.cases[0].config]
    assert [r["hash"] for r in out] == [c.hash for c in spec.cases]
    assert out[0]["status"] == "pass" and len(read_rows(tmp_path)) == 4
    assert env.run_envelope(tmp_path, quick=True, executor=_NoRun()) == out  # now complete: free


@pytest.mark.slow
def test_quick_figure_on_the_pool(tmp_path: Path) -> None:
    """`hlip figures envelope --quick` end to end: four 2.5 s walks on the process pool, then a rerun
    that runs nothing."""
    from hlip.apps.figures_cli import run_figures

    manifest = run_figures(["envelope"], tmp_path, quick=True)
    files = manifest["figures"]["envelope"]["files"]
    assert files[:2] == ["envelope.png", "envelope.csv"]
    rows = read_rows(tmp_path / "sweeps" / f"envelope-{__version__}-quick")
    assert len(rows) == 4 and len({r["hash"] for r in rows}) == 4
    assert {(r["axes"]["sagittal"], r["axes"]["coronal"]) for r in rows} == {
        ("p1", "p1"), ("p1", "p2"), ("p2", "p1"), ("p2", "p2")
    }  # fmt: skip
    assert all(r["status"] in ("pass", "miss", "fall") and r["error"] is None for r in rows)
    assert all(r["summary"]["duration_s"] > 0 for r in rows)
    first = (tmp_path / "envelope.csv").read_text()
    again = run_figures(["envelope"], tmp_path, quick=True)
    assert again["figures"]["envelope"]["seconds"] < manifest["figures"]["envelope"]["seconds"]
    assert len(read_rows(tmp_path / "sweeps" / f"envelope-{__version__}-quick")) == 4
    assert (tmp_path / "envelope.csv").read_text() == first
    assert json.loads((tmp_path / "manifest.json").read_text())["figures"]["envelope"]["quick"] is True
