"""``hlip aslip optimize | walk | sweep``: JSON keys, exit codes, one-line errors."""

from __future__ import annotations

import json

import pytest

from hlip.apps.aslip_cli import parse_velocity_range
from hlip.cli import main


@pytest.fixture(scope="module")
def gait_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("aslip")
    mp = pytest.MonkeyPatch()
    mp.setenv("HLIP_CACHE_DIR", str(d))
    yield d / "gait.json", mp
    mp.undo()


@pytest.fixture
def optimized_gait(gait_file):
    """The gait file, optimized here when no earlier test wrote it (pytest-xdist may run the tests of
    this module on different workers, so ``test_optimize_json`` need not have run first)."""
    path, _ = gait_file
    if not path.exists():
        from hlip.aslip import get_gait
        from hlip.robots.cassie.leg_spring import cassie_aslip_params

        get_gait(cassie_aslip_params(), path=path)
    return path


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_optimize_json(gait_file, capsys):
    path, _ = gait_file
    code, out, _ = _run(capsys, ["aslip", "optimize", "--out", str(path), "--json"])
    assert code == 0
    d = json.loads(out)
    for k in (
        "success",
        "solve_time_s",
        "iterations",
        "cost",
        "t_ssp",
        "t_dsp",
        "velocity",
        "resimulation",
    ):
        assert k in d
    assert d["success"] is True and abs(d["velocity"]) < 1e-6 and d["resimulation"]["defect"] < 1e-2
    assert d["resimulation"]["fell"] is False
    assert path.exists()


def test_walk_json(optimized_gait, capsys):
    path = optimized_gait
    code, out, _ = _run(
        capsys, ["aslip", "walk", "--orbit", "p2", "--velocity", "0.3", "--gait", str(path), "--json"]
    )
    assert code == 0
    d = json.loads(out)
    assert d["fell"] is False
    steps = d["steps"]
    after = [s for s in steps if s["t"] >= 2.0]
    assert len(after) >= 20
    assert set(steps[0]) >= {"t", "t_ssp", "t_dsp", "step_length", "velocity"}
    assert abs(d["converged"]["velocity_error"]) < 0.1


def test_walk_uses_cached_gait_and_text_output(gait_file, capsys):
    code, out, err = _run(capsys, ["aslip", "walk", "--velocity", "0.4", "--duration", "3.8"])
    # the ramp ends at 2 + 0.4 / 0.3 = 3.33 s: of the last 3 steps (P1) before 3.8 s, some began
    # before it, so the text says so
    assert code == 0 and "NOT converged (run too short)" in out and "hlip: warning: run too short" in err


def test_sweep_json(optimized_gait, capsys):
    path = optimized_gait
    code, out, err = _run(
        capsys, ["aslip", "sweep", "--velocities", "0.2,0.6", "--gait", str(path), "--json"]
    )
    assert code == 0
    d = json.loads(out)
    assert [r["velocity_command"] for r in d["results"]] == [0.2, 0.6]
    assert d["max_abs_velocity_error"] < 0.1 and d["any_fell"] is False
    assert d["indexing"] == "touchdown" and d["flow"] == "realised"
    assert "walks" in err  # progress on stderr


def test_sweep_domain_indexing_option(optimized_gait, capsys):
    path = optimized_gait
    argv = ["aslip", "sweep", "--velocities", "0.9", "--gait", str(path), "--json", "--indexing", "domain"]
    argv += ["--hlip", "gait", "--pushoff", "length"]  # the plain replay, whose period this checks
    code, out, _ = _run(capsys, argv)
    assert code == 0
    d = json.loads(out)
    (r,) = d["results"]
    assert d["indexing"] == "domain" and r["fell"] is False
    # domain indexing restarts the gait's DSP at touchdown: the step period is not held at speed
    # (0.348 s instead of 0.350 s; step indexing: within 1.2 ms)
    assert r["t_ssp"] + r["t_dsp"] < d["hlip"]["t_ssp"] + d["hlip"]["t_dsp"] - 2e-3


def test_walk_records_the_controller_and_the_plain_options_are_biased(optimized_gait, capsys):
    """The JSON names the stepping model and push-off output it ran with; the plain pair (the gait's
    H-LIP, replayed length) converges slower than the command at 0.6 m/s, the default within 2 %."""
    base = ["aslip", "walk", "--velocity", "0.6", "--gait", str(optimized_gait), "--json"]
    code, out, _ = _run(capsys, base)
    d = json.loads(out)
    assert code == 0 and d["hlip_model"] == "matched" and d["pushoff"] == "vertical"
    assert abs(d["converged"]["velocity_error"]) < 0.02 and d["converged"]["step_length_spread"] < 1e-3
    code, out, _ = _run(capsys, [*base, "--hlip", "gait", "--pushoff", "length"])
    d = json.loads(out)
    assert code == 0 and d["hlip_model"] == "gait" and d["pushoff"] == "length"
    assert d["converged"]["velocity_error"] < -0.03


@pytest.mark.parametrize(
    "argv",
    [
        ["aslip", "walk", "--velocity", "5"],
        ["aslip", "walk", "--velocity", "nan"],
        ["aslip", "walk", "--orbit", "p3", "--velocity", "0.1"],
        ["aslip", "walk", "--velocity", "0.1", "--duration", "-1"],
        ["aslip", "walk", "--velocity", "0.1", "--x-minus", "2"],
        ["aslip", "walk", "--velocity", "0.1", "--indexing", "bogus"],
        ["aslip", "walk", "--velocity", "0.1", "--hlip", "bogus"],
        ["aslip", "sweep", "--velocities", "0.1", "--pushoff", "bogus"],
        ["aslip", "sweep", "--velocities", "0.9:0.1:0.1"],
        ["aslip", "sweep", "--velocities", "a,b"],
        ["aslip"],
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hlip: error:")


def test_missing_gait_file_exits_2(capsys, tmp_path):
    code = main(["aslip", "walk", "--velocity", "0.1", "--gait", str(tmp_path / "none.json")])
    assert code == 2
    assert "gait file" in capsys.readouterr().err


def test_parse_velocity_range():
    assert parse_velocity_range("0.1:0.9:0.1") == pytest.approx([0.1 * i for i in range(1, 10)])
    assert parse_velocity_range("0.3") == [0.3]
