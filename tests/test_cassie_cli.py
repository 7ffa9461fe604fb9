"""``hlip cassie walk``: argument errors exit 2 with one line; a short run prints the summary JSON."""

from __future__ import annotations

import json

import pytest

from hlip.cli import main


@pytest.mark.parametrize(
    "argv",
    [
        ["cassie", "walk", "--sagittal", "p3"],
        ["cassie", "walk", "--velocity", "0.1"],
        ["cassie", "walk", "--velocity", "0.1", "3"],
        ["cassie", "walk", "--duration", "-1"],
        ["cassie", "walk", "--duration", "nan"],
        ["cassie", "walk", "--aslip-leg", "rigid"],
        ["cassie", "walk", "--qp", "lqr"],
        ["cassie", "walk", "--model-error", "on"],
    ],
)
def test_bad_arguments_exit_2(argv, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hlip: error:")


def test_short_walk_json_and_log(capsys, tmp_path) -> None:
    log = tmp_path / "w"
    code = main(["cassie", "walk", "--duration", "1.1", "--json", "--log", str(log)])
    assert code == 0
    out, err = capsys.readouterr()
    summary = json.loads(out)
    assert summary["fell"] is False and summary["composition"] == "sP2-cP2"
    assert len(summary["final_velocity"]) == 2
    assert "realtime factor" in err  # progress line each simulated second
    assert (tmp_path / "w.npz").is_file() and (tmp_path / "w.json").is_file()


def test_aslip_leg_option_reaches_the_walk_config(capsys, tmp_path) -> None:
    """--gait aslip maps the aSLIP's physical leg by default; --aslip-leg actuated selects L."""
    log = tmp_path / "a"
    argv = ["cassie", "walk", "--duration", "1.1", "--gait", "aslip", "--aslip-leg", "actuated"]
    assert main([*argv, "--json", "--log", str(log)]) == 0
    capsys.readouterr()
    config = json.loads((tmp_path / "a.json").read_text())["config"]
    assert config["gait_source"] == "aslip" and config["aslip_mapping"]["leg"] == "actuated"


def test_qp_and_model_error_options_reach_the_walk_config(capsys, tmp_path) -> None:
    """--qp clf and --model-error off are recorded in the log's config; the JSON has the issue-9 keys."""
    log = tmp_path / "q"
    argv = ["cassie", "walk", "--duration", "1.1", "--qp", "clf", "--model-error", "off"]
    assert main([*argv, "--json", "--log", str(log)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["placement_error_rms"]) == {"step_length", "step_width"}
    assert 0.0 <= summary["clf_active_fraction"] <= 1.0 and 0.0 <= summary["saturation_fraction"] <= 1.0
    config = json.loads((tmp_path / "q.json").read_text())["config"]
    assert config["qp"] == "clf" and config["gait"]["model_error"] == "off"
