"""hlip sweep: spec validation, the pool (rows for raising/falling/dying/hanging cases), resume,
SIGKILL + resume, the report, and (when Ray is installed) the same sweep on a local Ray."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hlip import cli
from hlip.config import config_hash
from hlip.errors import ConfigError, InvalidParameter
from hlip.sweep import (
    ProcessPool,
    ResultsWriter,
    format_report,
    load_spec,
    parse_spec,
    pass_map_panels,
    read_rows,
    results_path,
    run_sweep,
    summarize,
    write_pass_map,
)
from hlip.sweep.executor import WORKER_THREAD_ENV, Inline, call_with_timeout
from hlip.sweep.ray_backend import RayExecutor, ray_available
from hlip.sweep.report import latest_per_case

TESTS = Path(__file__).resolve().parent
FAKE = "_sweep_fake:RUNNER"


def _fake_spec(**extra: Any) -> dict[str, Any]:
    return {"runner": FAKE, "name": "fake", "axes": {"x": [0.0, 1.0, 2.0]}, **extra}


def _spec_error(data: dict[str, Any]) -> str:
    with pytest.raises(ConfigError) as info:
        parse_spec(data, where="s.toml")
    text = str(info.value)
    assert "\n" not in text and text.startswith("s.toml")
    return text


# --- specs ---------------------------------------------------------------------------------------


def test_product_of_axes_times_listed_cases() -> None:
    spec = parse_spec(
        {
            "runner": FAKE,
            "axes": {"x": [0.0, 1.0], "mode": ["ok", "fall"]},
            "cases": [{"y": 0.5}, {"y": -0.5, "sleep_s": 0.1}],
            "keep": ["value"],
            "timeout_s": 5,
        },
        where="s.toml",
    )
    assert len(spec.cases) == 8 and [c.index for c in spec.cases] == list(range(8))
    assert spec.cases[0].axes == {"x": 0.0, "mode": "ok", "y": 0.5}
    assert spec.cases[3].axes == {"x": 1.0, "mode": "fall", "y": 0.5}
    assert spec.cases[5].axes == {"x": 0.0, "mode": "fall", "y": -0.5, "sleep_s": 0.1}
    assert spec.cases[5].config.mode == "fall" and spec.cases[5].config.sleep_s == 0.1
    assert all(c.hash == config_hash(c.config) for c in spec.cases)
    assert len({c.hash for c in spec.cases}) == 8
    assert spec.keep == ("value",) and spec.timeout_s == 5.0 and spec.name == "s"
    override = parse_spec({"runner": FAKE, "axes": {"x": [0.0]}, "cases": [{"x": 5.0}, {}]})
    assert [c.config.x for c in override.cases] == [5.0, 0.0]


def test_toml_dotted_and_quoted_keys_are_the_same_axis(tmp_path: Path) -> None:
    a = tmp_path / "a.toml"
    a.write_text("[axes]\nplanner.gait.t_ssp_s = [0.3, 0.4]\n[base]\nduration = 2.0\n")
    b = tmp_path / "b.toml"
    b.write_text('[axes]\n"planner.gait.t_ssp_s" = [0.3, 0.4]\n[base]\nduration = 2.0\n')
    sa, sb = load_spec(a), load_spec(b)
    assert [c.hash for c in sa.cases] == [c.hash for c in sb.cases]
    assert [c.config.planner.gait.t_ssp_s for c in sa.cases] == [0.3, 0.4]
    assert all(c.config.duration == 2.0 for c in sa.cases)


@pytest.mark.parametrize(
    ("data", "fragments"),
    [
        (
            {"axes": {"x": [1.0]}, "axis": {}},
            ["unknown key 'axis'", "name, runner, keep, timeout_s, base, axes"],
        ),
        ({"axes": {"sagital": ["p1"]}}, ["unknown config key 'sagital'", "sagittal, coronal"]),
        ({"axes": {"sagittal": ["p1", "p3"]}}, ["invalid sagittal = 'p3'", "one of 'p1', 'p2'"]),
        ({"axes": {"planner.gait.t_ssp_s": []}}, ["axis 'planner.gait.t_ssp_s' is empty"]),
        ({"axes": {"duration": 10.0}}, ["axis 'duration' = 10.0", "must be a list"]),
        ({"axes": {"velocity": [[0.2, 0.0], [2.0, 0.0]]}}, ["velocity=[2.0, 0.0]", "two numbers in [-1, 1]"]),
        (
            {"base": {"planner": {"gait": {"t_sp_s": 1}}}, "axes": {"x": [1]}},
            ["[base]", "unknown config key 'planner.gait.t_sp_s'"],
        ),
        (
            {
                "base": {"planner": {"gait_source": "simple"}},
                "axes": {"planner.gait_timing": ["cassie", "aslip"]},
            },
            ["planner.gait_timing='aslip'", "'cassie' unless gait_source='aslip'"],
        ),
        (
            {"axes": {"duration": [1.0]}, "keep": ["fell", "speed"]},
            ["keep entry 'speed'", "composition, command"],
        ),
        ({"axes": {"duration": [1.0]}, "timeout_s": 0}, ["timeout_s = 0", "> 0"]),
        ({"axes": {"duration": [1.0]}, "runner": "walker"}, ["runner = 'walker'", "one of 'walk'"]),
        ({"axes": {"duration": [1.0, 1]}}, ["case 1", "same config as case 0"]),
        ({}, ["nothing to sweep"]),
        ({"cases": []}, ["cases is empty"]),
    ],
)
def test_spec_errors_name_the_place_and_the_choices(data: dict[str, Any], fragments: list[str]) -> None:
    msg = _spec_error(data)
    for fragment in fragments:
        assert fragment in msg, (fragment, msg)


def test_bad_spec_exits_2_with_one_line_before_anything_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text('[axes]\nsagittal = ["p1", "p2"]\ncoronal = []\n')
    out = tmp_path / "out"
    assert cli.main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"hlip: error: {spec} [axes]: axis 'coronal' is empty: give at least one value\n"
    assert not out.exists()
    assert cli.main(["sweep", str(tmp_path / "none.toml"), "--out", str(out)]) == 2
    assert "a readable file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        cli.main(["sweep", str(spec), "--out", str(out), "--jobs", "0"])
    assert info.value.code == 2
    assert (
        capsys.readouterr().err
        == "hlip: error: argument --jobs: invalid value '0': must be an integer >= 1\n"
    )


def test_study_specs_cover_their_grids(capsys: pytest.CaptureFixture[str]) -> None:
    studies = TESTS.parent / "studies"
    env = load_spec(studies / "envelope.toml")
    assert len(env.cases) >= 40
    assert {(c.config.sagittal, c.config.coronal) for c in env.cases} == {
        ("p1", "p1"), ("p1", "p2"), ("p2", "p1"), ("p2", "p2")
    }  # fmt: skip
    v = [c.config.velocity for c in env.cases]
    assert min(x for x, _ in v) == -0.6 and max(x for x, _ in v) == 1.0
    assert min(y for _, y in v) == -0.3 and max(y for _, y in v) == 0.3
    diagonals = [(x, y) for x, y in v if x != 0 and y != 0]
    assert diagonals and all(abs(x) <= 0.6 and abs(y) <= 0.2 for x, y in diagonals)
    assert all(c.config.duration == 10.0 and c.config.command_time == 3.5 for c in env.cases)
    push = load_spec(studies / "push.toml")
    assert all(c.config.velocity == (0.2, 0.0) and len(c.config.pushes) == 1 for c in push.cases)
    directions = {tuple(float(np.sign(f)) for f in c.config.pushes[0].force_n) for c in push.cases}
    assert directions == {(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)}
    assert sorted({max(abs(f) for f in c.config.pushes[0].force_n) for c in push.cases}) == [
        100.0,
        200.0,
        300.0,
    ]
    assert cli.main(["sweep", str(studies / "envelope.toml"), "--dry-run", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert listed["n_cases"] == len(env.cases) and listed["cases"][0]["hash"] == env.cases[0].hash


# --- the pool ------------------------------------------------------------------------------------


@pytest.fixture
def on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """The fake runner's module importable here and in subprocesses (pool workers, Ray, the CLI)."""
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))


def test_pool_records_every_case_whatever_happens(tmp_path: Path, on_path: None) -> None:
    spec = parse_spec(
        {
            "runner": FAKE,
            "name": "mixed",
            "timeout_s": 3.0,
            "cases": [
                {"x": 1.0, "y": 2.0},
                {"x": 2.0, "mode": "raise"},
                {"x": 3.0, "mode": "fall"},
                {"x": 4.0, "mode": "die"},
                {"x": 5.0, "sleep_s": 120.0},
                {"x": 6.0, "sleep_s": 0.2},
                {"x": 7.0},
            ],
        }
    )
    with ProcessPool(2) as pool:
        outcome = run_sweep(spec, tmp_path, pool, progress=False)
    rows = {r["axes"]["x"]: r for r in read_rows(tmp_path)}
    assert sorted(rows) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    assert {x: r["status"] for x, r in rows.items()} == {
        1.0: "pass",
        2.0: "error",
        3.0: "fall",
        4.0: "error",
        5.0: "timeout",
        6.0: "pass",
        7.0: "pass",
    }
    assert rows[1.0]["summary"]["value"] == 3.0 and rows[1.0]["error"] is None
    assert rows[2.0]["error"] == "RuntimeError: boom at x=2.0"
    assert "worker died (exit code 3)" in rows[4.0]["error"]
    # the 120 s case was stopped by its alarm at 3 s (plus, at most, a fresh worker's start-up); the
    # alarm's clock and the latency's differ by up to a few ms (measured 2.9991 s once)
    assert (
        rows[5.0]["error"] == "ran past the per-case timeout of 3 s" and 2.9 <= rows[5.0]["latency_s"] < 60.0
    )
    assert rows[7.0]["config"] == {"x": 7.0, "y": 0.0, "mode": "ok", "sleep_s": 0.0}
    assert {r["hash"] for r in rows.values()} == {c.hash for c in spec.cases}
    # (which worker ran which case is the scheduler's choice: on a loaded machine one worker ran all
    # three passing cases, so the rows' workers are not asserted here)
    assert outcome.counts == {"pass": 3, "miss": 0, "fall": 1, "error": 2, "timeout": 1}
    assert json.loads((tmp_path / "spec.json").read_text())["n_cases"] == 7


def test_pool_workers_get_one_blas_thread_unless_set(monkeypatch: pytest.MonkeyPatch) -> None:
    """Workers start with WORKER_THREAD_ENV (a variable set by the user is kept), and the driver's
    own environment is left as it was."""
    for key in WORKER_THREAD_ENV:
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    keys = list(WORKER_THREAD_ENV)
    with ProcessPool(1) as pool:
        seen = {keys[o.index]: o.value for o in pool.imap_unordered(os.getenv, keys, None)}
    assert seen == {**dict.fromkeys(keys, "1"), "OMP_NUM_THREADS": "3"}
    assert [k for k in keys if k in os.environ] == ["OMP_NUM_THREADS"]


def test_inline_executor_runs_in_order_in_this_process() -> None:
    out = list(Inline().imap_unordered(lambda x: (x, os.getpid()), [3, 1, 2], None))
    assert [o.index for o in out] == [0, 1, 2] and [o.value for o in out] == [
        (3, os.getpid()),
        (1, os.getpid()),
        (2, os.getpid()),
    ]
    (bad,) = Inline().imap_unordered(lambda x: 1 / x, [0], None)
    assert (
        bad.failure is not None and bad.failure.kind == "crash" and "ZeroDivisionError" in bad.failure.message
    )
    (slow,) = Inline().imap_unordered(time.sleep, [5.0], 0.2)
    assert slow.failure is not None and slow.failure.kind == "timeout" and slow.latency_s < 2.0


def test_call_with_timeout_interrupts_the_case_not_the_worker() -> None:
    def swallowing(x: float) -> float:
        try:
            time.sleep(x)
        except Exception:  # a runner's own broad except cannot swallow the timeout
            return -1.0
        return x

    t0 = time.monotonic()
    assert call_with_timeout(swallowing, 30.0, 0.2) == ("timeout", "ran past the per-case timeout of 0.2 s")
    assert time.monotonic() - t0 < 5.0
    assert call_with_timeout(swallowing, 0.01, 5.0) == ("ok", 0.01)
    assert call_with_timeout(lambda x: 1 / x, 0, 5.0) == ("error", "ZeroDivisionError: division by zero")
    assert call_with_timeout(swallowing, 0.01, None) == ("ok", 0.01)
    time.sleep(0.3)  # the alarm was disarmed: nothing fires later


def test_resume_skips_recorded_cases_and_refuses_a_full_dir_without_it(tmp_path: Path, on_path: None) -> None:
    small = parse_spec(_fake_spec())
    with ProcessPool(2) as pool:
        first = run_sweep(small, tmp_path, pool, progress=False)
        assert (first.n_run, first.n_skipped) == (3, 0)
        with pytest.raises(ConfigError, match="already holds 3 sweep results: pass --resume"):
            run_sweep(small, tmp_path, pool, progress=False)
        again = run_sweep(small, tmp_path, pool, resume=True, progress=False)
        assert (again.n_run, again.n_skipped) == (0, 3)
        bigger = parse_spec(_fake_spec(axes={"x": [0.0, 1.0, 2.0, 3.0, 4.0]}))
        more = run_sweep(bigger, tmp_path, pool, resume=True, progress=False)
    assert (more.n_run, more.n_skipped) == (2, 3)
    rows = read_rows(tmp_path)
    assert sorted(r["axes"]["x"] for r in rows) == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_an_interrupted_sweep_stops_its_workers_and_keeps_its_rows(tmp_path: Path, on_path: None) -> None:
    spec = parse_spec(_fake_spec(axes={"x": [float(x) for x in range(8)]}, base={"sleep_s": 0.3}))

    def interrupt(row: dict[str, Any], done: int, total: int) -> None:
        if done == 2:
            raise KeyboardInterrupt

    with ProcessPool(2) as pool, pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path, pool, progress=False, on_row=interrupt)
    rows = read_rows(tmp_path)
    assert len(rows) == 2
    time.sleep(0.5)
    assert not any(_alive(r["summary"]["pid"]) for r in rows)


def test_torn_last_line_is_skipped_and_cut_before_appending(tmp_path: Path) -> None:
    with ResultsWriter(tmp_path) as w:
        w.append({"hash": "a", "status": "pass"})
    with results_path(tmp_path).open("ab") as fh:
        fh.write(b'{"hash": "b", "sta')
    assert [r["hash"] for r in read_rows(tmp_path)] == ["a"]
    with ResultsWriter(tmp_path) as w:
        w.append({"hash": "c", "status": "fall"})
    lines = results_path(tmp_path).read_text().splitlines()
    assert [json.loads(line)["hash"] for line in lines] == ["a", "c"]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}").exists() and "zombie" not in Path(f"/proc/{pid}/status").read_text()


def test_sigkill_midway_then_resume_loses_and_duplicates_nothing(tmp_path: Path, on_path: None) -> None:
    spec = tmp_path / "slow.toml"
    spec.write_text(f'runner = "{FAKE}"\n[base]\nsleep_s = 0.4\n[axes]\nx = {list(range(12))}\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "hlip.cli", "sweep", str(spec), "--out", str(out), "--jobs", "2"]
    proc = subprocess.Popen([*cmd, "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while len(read_rows(out)) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = read_rows(out)
    assert 3 <= len(before) < 12, "the sweep must be killed midway"
    workers = {r["summary"]["pid"] for r in before}
    time.sleep(1.0)
    assert not any(_alive(pid) for pid in workers), "the pool's workers die with the driver"
    done = subprocess.run([*cmd, "--resume", "--json"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["n_skipped"] == len(before) and report["n_run"] == 12 - len(before)
    rows = read_rows(out)
    assert sorted(r["axes"]["x"] for r in rows) == [float(x) for x in range(12)]
    assert len({r["hash"] for r in rows}) == 12 == len(rows)
    assert rows[: len(before)] == before


# --- report --------------------------------------------------------------------------------------


def _rows() -> list[dict[str, Any]]:
    def row(
        i: int, s: str, vx: float, vy: float, status: str, err: list[float] | None = None
    ) -> dict[str, Any]:
        summary = {"final_velocity": [vx, vy], "velocity_error": err or [0.0, 0.0]}
        axes = {"sagittal": s, "velocity": [vx, vy]}
        return {"hash": f"h{i}", "case": i, "axes": axes, "status": status, "summary": summary, "error": None}

    return [
        row(0, "p1", 0.0, 0.0, "pass"),
        row(1, "p1", 0.5, 0.0, "miss", [-0.2, 0.0]),
        row(2, "p1", 1.0, 0.0, "miss", [-0.3, 0.1]),
        row(3, "p2", 0.0, 0.3, "fall"),
        row(4, "p2", 0.5, -0.3, "pass"),
        {**row(5, "p2", 1.0, 0.0, "error"), "error": "RuntimeError: x"},
    ]


def test_summarize_counts_groups_and_ranks_the_worst() -> None:
    report = summarize(_rows())
    assert report["counts"] == {"pass": 2, "miss": 2, "fall": 1, "error": 1, "timeout": 0}
    assert report["groups"]["sagittal=p1"] == {"pass": 1, "miss": 2, "fall": 0, "error": 0, "timeout": 0}
    assert [w["case"] for w in report["worst"]] == [5, 3, 2, 1]
    assert report["duplicates"] == 0 and summarize([*_rows(), _rows()[0]])["duplicates"] == 1
    text = format_report(report)
    assert "sagittal=p2" in text and "case   5 error" in text and "RuntimeError: x" in text


def test_report_counts_the_latest_row_of_each_case() -> None:
    """A rerun of a case under changed defaults (new hash, same axes) supersedes its old row: the
    counts, groups and worst cases use the new row only; a plain duplicate is superseded too."""
    old = _rows()
    rerun = {**old[3], "hash": "h3-new", "status": "pass", "summary": {"final_velocity": [0.0, 0.3]}}
    rows = [*old, rerun, old[0]]
    report = summarize(rows)
    assert report["n_rows"] == 8 and report["n_cases"] == 6
    assert report["superseded"] == 2 and report["duplicates"] == 1
    assert report["counts"] == {"pass": 3, "miss": 2, "fall": 0, "error": 1, "timeout": 0}
    assert 3 not in [w["case"] for w in report["worst"]]
    other_spec = [{**r, "spec": "b"} for r in old]
    assert summarize([*old, *other_spec])["superseded"] == 0
    assert [r["hash"] for r in latest_per_case(rows)] == ["h1", "h2", "h4", "h5", "h3-new", "h0"]


def test_pass_map_panels_and_figure(tmp_path: Path) -> None:
    panels = pass_map_panels(_rows())
    assert [p.title for p in panels] == ["sagittal=p1", "sagittal=p2"]
    assert (panels[0].xlabel, panels[0].ylabel) == ("velocity[0]", "velocity[1]")
    assert panels[1].points == ((0.0, 0.3, "fall"), (0.5, -0.3, "pass"), (1.0, 0.0, "error"))
    # a velocity map: the achieved final velocity per point, none for the fall
    assert panels[1].achieved == (None, (0.5, -0.3), (1.0, 0.0))
    other = [{**r, "axes": {"sagittal": r["axes"]["sagittal"], "x": r["axes"]["velocity"]}} for r in _rows()]
    assert pass_map_panels(other)[0].achieved == ()  # not the commanded velocity: no arrows
    path = write_pass_map(_rows(), tmp_path / "map.png")
    assert path.stat().st_size > 5000

    import matplotlib.pyplot as plt

    from hlip.plotting.sweep_plots import plot_pass_map

    fig, ax = plt.subplots()
    artists = plot_pass_map(ax, panels[0].points, xlabel="vx")
    assert [a.get_label() for a in artists] == ["pass (1)", "miss (2)"]
    with_arrows = plot_pass_map(ax, panels[1].points, achieved=panels[1].achieved)
    assert sum(type(a).__name__ == "Annotation" for a in with_arrows) == 2
    with pytest.raises(ValueError, match="achieved has 1 entries"):
        plot_pass_map(ax, panels[1].points, achieved=[None])
    plt.close(fig)


def test_report_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with ResultsWriter(tmp_path) as w:
        for r in _rows():
            w.append(r)
    assert cli.main(["sweep", "report", str(tmp_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["counts"]["miss"] == 2 and Path(report["figure"]) == tmp_path / "pass_map.png"
    assert (tmp_path / "pass_map.png").exists()
    assert cli.main(["sweep", "report", str(tmp_path / "empty")]) == 2
    assert capsys.readouterr().err.startswith("hlip: error: invalid DIR = ")


# --- real walks and Ray --------------------------------------------------------------------------


@pytest.mark.slow
def test_small_walk_sweep_on_the_pool(tmp_path: Path) -> None:
    spec_path = tmp_path / "walk.toml"
    spec_path.write_text(
        'keep = ["composition", "fell", "duration_s", "final_velocity"]\n'
        '[base]\nduration = 1.5\ncommand_time = 1.0\n[axes]\nsagittal = ["p1", "p2"]\n'
    )
    spec = load_spec(spec_path)
    with ProcessPool(2) as pool:
        outcome = run_sweep(spec, tmp_path / "out", pool, progress=False)
    rows = read_rows(tmp_path / "out")
    assert outcome.n_run == 2 and len(rows) == 2
    for row in rows:
        assert row["status"] in ("pass", "miss") and row["error"] is None, row
        assert row["summary"]["fell"] is False and row["summary"]["duration_s"] == pytest.approx(
            1.5, abs=1e-3
        )
        assert row["config"]["sagittal"] == row["axes"]["sagittal"] and row["config"]["duration"] == 1.5
        assert row["summary"]["composition"] == f"s{row['axes']['sagittal'].upper()}-cP2"


@pytest.mark.slow
@pytest.mark.skipif(not ray_available(), reason="Ray is not installed (pip install 'hlip[ray]')")
def test_ray_gives_the_same_rows_as_the_pool(tmp_path: Path, on_path: None) -> None:
    data = {
        "runner": FAKE,
        "timeout_s": 15.0,
        "cases": [
            {"x": 1.0},
            {"x": 2.0, "mode": "raise"},
            {"x": 3.0, "mode": "fall"},
            {"x": 4.0, "sleep_s": 40.0},
            {"x": 5.0, "mode": "die"},
        ],
        "axes": {"y": [0.0, 0.5]},
    }
    spec = parse_spec(data)
    with ProcessPool(2) as pool:
        run_sweep(spec, tmp_path / "pool", pool, progress=False)
    with RayExecutor("auto", jobs=2) as ray_exec:
        assert ray_exec.workers == 2
        outcome = run_sweep(spec, tmp_path / "ray", ray_exec, progress=False)
    assert outcome.backend == "ray" and outcome.n_run == 10

    def table(out: Path) -> dict[str, tuple[str, Any]]:
        return {r["hash"]: (r["status"], r["summary"].get("value")) for r in read_rows(out)}

    assert table(tmp_path / "ray") == table(tmp_path / "pool")
    statuses = sorted(s for s, _ in table(tmp_path / "ray").values())
    assert statuses == ["error"] * 4 + ["fall"] * 2 + ["pass"] * 2 + ["timeout"] * 2


def test_ray_missing_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    assert not ray_available()
    with pytest.raises(InvalidParameter, match=r"pip install 'hlip\[ray\]'"):
        RayExecutor("auto")
