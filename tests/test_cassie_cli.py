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
        ["cassie", "walk", "--set", "wbc.weights.formulation=lqr"],
        ["cassie", "walk", "--set", "wbc.weights.torgue=1e-3"],  # unknown key
        ["cassie", "walk", "--set", "wbc.solver.name=cvxopt"],  # not a choice
        ["cassie", "walk", "--set", "wbc.eps_s=-1"],  # the node's own validation
        ["cassie", "walk", "--set", "planner.gait.t_ssp_s=fast"],  # not a number
        ["cassie", "walk", "--set", "duration"],  # no '='
        ["cassie", "walk", "--solver", "cvxopt"],
        ["cassie", "push", "--set", "nope=1"],
        ["cassie", "walk", "--config", "/nonexistent/tree.toml"],
    ],
)
def test_bad_arguments_exit_2(argv, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hlip: error:")


def test_unknown_key_names_the_key_and_the_valid_ones(capsys) -> None:
    assert main(["cassie", "walk", "--set", "wbc.weights.torgue=1e-3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "wbc.weights.torgue" in err and "torque" in err, err


def test_print_config_prints_the_resolved_tree(capsys, tmp_path) -> None:
    """--print-config: the tree as JSON, exit 0, nothing simulated; flags, the file and --set land in it
    (file, then the flags given, then each --set)."""
    from hlip.config import from_dict
    from hlip.sim.walk import WalkConfig

    toml = tmp_path / "tree.toml"
    toml.write_text('coronal = "p1"\nduration = 4.0\n[wbc.weights]\ntorque = 3e-4\n')
    argv = ["cassie", "walk", "--sagittal", "p1", "--coronal", "p2", "--velocity", "0.2", "0"]
    assert main([*argv, "--config", str(toml), "--set", "wbc.eps_s=0.1", "--print-config"]) == 0
    out, err = capsys.readouterr()
    tree = json.loads(out)
    cfg = from_dict(WalkConfig, tree)
    assert (cfg.sagittal, cfg.coronal, cfg.velocity, cfg.duration) == ("p1", "p2", (0.2, 0.0), 4.0)
    assert cfg.wbc.weights.torque == 3e-4 and cfg.wbc.eps_s == 0.1 and cfg.wbc.solver.name == "active-set"
    assert set(tree) >= {"planner", "wbc", "robot", "estimator"} and "realtime factor" not in err
    assert main(["cassie", "walk", "--solver", "osqp", "--print-config"]) == 0
    assert json.loads(capsys.readouterr().out)["wbc"]["solver"]["name"] == "osqp"


@pytest.mark.parametrize(
    ("velocity", "warned"),
    [(("0.2", "0"), False), (("1.0", "0"), False), (("0", "-0.3"), False), (("0.6", "0.2"), False),
     (("1.0", "0.1"), True), (("0", "0.5"), True), (("-0.8", "0"), True), (("0.6", "-0.3"), True)],
)  # fmt: skip
def test_a_command_outside_the_measured_envelope_warns(capsys, velocity, warned) -> None:
    """Inside [-1, 1] per axis every command runs; outside the measured envelope's polygon one warning
    line goes to stderr (here with --print-config: nothing simulated)."""
    assert main(["cassie", "walk", "--velocity", *velocity, "--print-config"]) == 0
    err = capsys.readouterr().err
    assert ("outside the measured envelope" in err) is warned, err
    assert err.count("\n") == (1 if warned else 0)


def test_push_takes_the_solver_and_estimator_shortcuts(capsys) -> None:
    """``hlip cassie push`` applies --solver, --estimator and --sensors to the trials' tree, and a --set
    after them wins (file, shortcuts, then --set, as for ``walk``)."""
    argv = ["cassie", "push", "--solver", "osqp", "--estimator", "inekf", "--sensors", "noisy"]
    assert main([*argv, "--print-config"]) == 0
    tree = json.loads(capsys.readouterr().out)
    assert tree["wbc"]["solver"]["name"] == "osqp"
    assert tree["estimator"]["name"] == "inekf" and tree["estimator"]["sensors"]["mode"] == "noisy"
    assert main([*argv, "--set", "estimator.name=truth", "--print-config"]) == 0
    assert json.loads(capsys.readouterr().out)["estimator"]["name"] == "truth"


def test_set_of_a_qp_weight_changes_the_run_and_its_config(capsys) -> None:
    """The same short walk with the torque weight x100: other torques (the cost changed), so another
    motion (the lowest pelvis height, the final velocity; the largest torque ratio is no witness:
    with the noisy defaults both runs may touch a limit once, as main's noise seeds 1 and 3 do), and
    the "config" of its --json summary says so."""
    argv = ["cassie", "walk", "--duration", "1.05", "--gait", "simple", "--json"]
    assert main(argv) == 0
    base = json.loads(capsys.readouterr().out)
    assert main([*argv, "--set", "wbc.weights.torque=1e-2"]) == 0
    heavy = json.loads(capsys.readouterr().out)
    assert base["config"]["wbc"]["weights"]["torque"] == 1e-4
    assert heavy["config"]["wbc"]["weights"]["torque"] == 1e-2
    assert base["config_hash"] != heavy["config_hash"]
    moved = max(
        abs(heavy["pelvis_height_min"] - base["pelvis_height_min"]),
        *(abs(a - b) for a, b in zip(heavy["final_velocity"], base["final_velocity"], strict=True)),
    )
    assert moved > 1e-3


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
    planner = config["planner"]
    assert planner["gait_source"] == "aslip" and planner["aslip_mapping"]["leg"] == "actuated"


def test_qp_and_model_error_options_reach_the_walk_config(capsys, tmp_path) -> None:
    """--qp clf and --model-error off are recorded in the log's config; the JSON has the issue-9 keys."""
    log = tmp_path / "q"
    argv = ["cassie", "walk", "--duration", "1.1", "--qp", "clf", "--model-error", "off"]
    assert main([*argv, "--json", "--log", str(log)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["placement_error_rms"]) == {"step_length", "step_width"}
    assert 0.0 <= summary["clf_active_fraction"] <= 1.0 and 0.0 <= summary["saturation_fraction"] <= 1.0
    config = json.loads((tmp_path / "q.json").read_text())["config"]
    assert config["wbc"]["weights"]["formulation"] == "clf"
    assert config["planner"]["gait"]["model_error"] == "off"
