"""Push robustness: the pulse is applied with exactly the requested impulse, the search logic, the
quick table."""

from __future__ import annotations

import json
import os
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hlip.config import dumps, from_dict, to_dict
from hlip.errors import InvalidParameter
from hlip.experiments import cassie_push as cp
from hlip.experiments.cassie_push import PushSettings, PushTrial, push_config, push_vector_n
from hlip.robots.cassie import load_model
from hlip.robots.config import RobotConfig
from hlip.sim.estimators import EstimatorConfig
from hlip.sim.loop import warm_up
from hlip.sim.walk import WalkConfig, run_walk
from hlip.sweep.executor import Inline

# The model folder: $MENAGERIE_ROOT/agility_cassie (conftest.py points MENAGERIE_ROOT at
# ../shared/menagerie when that exists and the variable is unset).
MENAGERIE = (
    Path(
        os.environ.get("MENAGERIE_ROOT", Path(__file__).resolve().parents[1].parent / "shared" / "menagerie")
    )
    / "agility_cassie"
)


def test_push_vectors_and_validation() -> None:
    assert push_vector_n("forward", 50.0) == (50.0, 0.0, 0.0)
    assert push_vector_n("lateral", 75.0) == (0.0, 75.0, 0.0)
    assert push_vector_n("right", 10.0) == (0.0, -10.0, 0.0)
    with pytest.raises(InvalidParameter):
        push_vector_n("up", 1.0)
    with pytest.raises(InvalidParameter):
        push_vector_n("forward", -1.0)
    with pytest.raises(InvalidParameter):
        PushSettings(step_n=50.0, max_n=25.0)
    base = WalkConfig(duration=1.0)
    cfg = push_config(base, "lateral", 120.0, t_s=0.5, duration_s=0.1)
    assert len(cfg.pushes) == 1
    p = cfg.pushes[0]
    assert (p.t_s, p.duration_s, p.force_n) == (0.5, 0.1, (0.0, 120.0, 0.0))
    assert from_dict(WalkConfig, json.loads(dumps(cfg))).pushes == cfg.pushes


def _record_xfrc(monkeypatch: pytest.MonkeyPatch) -> list[np.ndarray]:
    """Record the pelvis xfrc_applied that each mj_step integrates."""
    seen: list[np.ndarray] = []
    orig = mujoco.mj_step

    def spy(m: mujoco.MjModel, d: mujoco.MjData, *args: object) -> None:
        seen.append(d.xfrc_applied[m.body("cassie-pelvis").id].copy())
        orig(m, d, *args)

    monkeypatch.setattr(mujoco, "mj_step", spy)
    return seen


def test_pulse_impulse_is_force_times_duration(monkeypatch: pytest.MonkeyPatch) -> None:
    """Sum over the simulator's steps of xfrc_applied * dt equals F * 0.1 s (to one tick's rounding:
    an off-by-one tick would be 0.5 % of the impulse, the tolerance is 1e-9 relative)."""
    warm_up(load_model())  # its throwaway simulator's steps happen before the spy
    seen = _record_xfrc(monkeypatch)
    force = (30.0, -40.0, 0.0)
    # the truth estimator: the push's mechanics alone (the InEKF's warm-up would add a throwaway step)
    base = WalkConfig(
        duration=0.35, stand_time=5.0, command_time=5.0, estimator=EstimatorConfig(name="truth")
    )
    cfg = push_config(base, "forward", 0.0, t_s=0.1, duration_s=0.1)
    cfg = from_dict(
        WalkConfig, {**to_dict(cfg), "pushes": [{"t_s": 0.1, "duration_s": 0.1, "force_n": force}]}
    )
    log = run_walk(cfg)
    dt = 0.0005
    f = np.array(seen)
    assert f.shape[0] == round(0.35 / dt)
    impulse = f.sum(axis=0) * dt
    np.testing.assert_allclose(impulse[:3], np.array(force) * 0.1, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(impulse[3:], 0.0)  # a pure force at the pelvis COM, no torque
    active = np.flatnonzero(np.abs(f[:, 0]) > 0)
    assert active.size == 200
    # the pulse sits at [0.1, 0.2) s of the logged time line
    assert log.t[active[0]] == pytest.approx(0.1, abs=dt / 2) and log.t[active[-1]] == pytest.approx(
        0.2 - dt, abs=dt / 2
    )


def _free_floating_model(tmp_path: Path, joint_damping: float = 100.0) -> Path:
    """Cassie with no gravity and no contacts: total linear momentum changes only through
    xfrc_applied. The joints get a large (implicit) damping so that the controller, which believes it
    stands, cannot spin the floating legs: the discrete-time momentum error of fast joint motion
    would otherwise reach a few % (measured 0.6-3 % with the shipped damping)."""
    spec = mujoco.MjSpec.from_file(str(MENAGERIE / "scene.xml"))
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    for j in spec.joints:
        if j.type != mujoco.mjtJoint.mjJNT_FREE:
            try:
                j.damping = joint_damping
            except TypeError:  # MuJoCo >= 4: damping is an array
                j.damping = [joint_damping, 0.0, 0.0]
    (tmp_path / "assets").symlink_to(MENAGERIE / "assets")
    path = tmp_path / "free.xml"
    path.write_text(spec.to_xml())
    return path


@pytest.mark.skipif(not MENAGERIE.is_dir(), reason="needs $MENAGERIE_ROOT/agility_cassie")
def test_pulse_momentum_on_a_free_floating_robot(tmp_path: Path) -> None:
    """M * (v_com(end) - v_com(0)) = F * 0.1 s while the controller runs (internal torques only)."""
    path = _free_floating_model(tmp_path)
    force = (60.0, -30.0, 20.0)
    cfg = WalkConfig(  # the truth estimator: a robot hanging free gives the InEKF no contact to lean on
        robot=RobotConfig(model=str(path)),
        duration=0.3,
        stand_time=5.0,
        command_time=5.0,
        stop_on_fall=False,
        estimator=EstimatorConfig(name="truth"),
    )
    cfg = from_dict(
        WalkConfig, {**to_dict(cfg), "pushes": [{"t_s": 0.1, "duration_s": 0.1, "force_n": force}]}
    )
    log = run_walk(cfg)
    model = mujoco.MjModel.from_xml_path(str(path))
    mass = float(model.body_subtreemass[1])
    dp = mass * (log.com_velocity[-1] - log.com_velocity[0])
    assert float(model.dof_damping[6]) == 100.0
    # the last logged row is the state before the last step: the pulse is over by then. One tick more
    # or less would be 0.5 % of the impulse; the tolerance is 0.1 % (measured error ~1e-5).
    np.testing.assert_allclose(
        dp, np.array(force) * 0.1, rtol=1e-3, atol=1e-3 * 0.1 * float(np.linalg.norm(force))
    )


def test_bisection_finds_the_largest_surviving_rung(monkeypatch: pytest.MonkeyPatch) -> None:
    """The search logic alone (trials replaced by a threshold at 137 N): bisection and ladder agree."""
    calls: list[float] = []

    def fake_trial(base: WalkConfig, direction: str, magnitude_n: float, settings: PushSettings) -> PushTrial:
        calls.append(magnitude_n)
        ok = magnitude_n <= 137.0
        return PushTrial(magnitude_n, ok, 8.1 if ok else 5.5, 0.9, 2, 0, 0.0)

    monkeypatch.setattr(cp, "push_trial", fake_trial)
    r = cp.max_survivable_push("p1", "p2", "lateral", PushSettings(step_n=25.0, max_n=400.0))
    assert r.max_survived_n == 125.0 and not r.censored
    assert len(calls) == 5  # 400, then bisection over 16 rungs
    assert [t.magnitude_n for t in r.trials] == sorted(calls)
    calls.clear()
    r2 = cp.max_survivable_push(
        "p1", "p2", "lateral", PushSettings(step_n=25.0, max_n=400.0, strategy="ladder")
    )
    assert r2.max_survived_n == 125.0 and calls == [25.0, 50.0, 75.0, 100.0, 125.0, 150.0]
    r3 = cp.max_survivable_push("p1", "p2", "lateral", PushSettings(step_n=25.0, max_n=100.0))
    assert r3.max_survived_n == 100.0 and r3.censored
    assert r.max_impulse_ns == pytest.approx(12.5)


@pytest.mark.slow
def test_quick_push_table(tmp_path: Path) -> None:
    paths = cp.make_cassie_push(tmp_path, quick=True)
    assert {p.name for p in paths} == {"cassie_push.png", "cassie_push.json"}
    data = json.loads((tmp_path / "cassie_push.json").read_text())
    (res,) = data["results"]
    assert res["composition"] == "sP1-cP2" and res["direction"] == "lateral"
    assert res["max_survived_n"] in (0.0, 200.0, 400.0)
    assert len(res["trials"]) >= 1
    for t in res["trials"]:
        if t["survived"]:
            assert t["end_time_s"] >= data["settings"]["duration_s"] - 0.01


def test_cli_push_json(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """``hlip cassie push --json``: one JSON document with the result (trials faked: a 90 N limit)."""
    from hlip.cli import main

    def fake_trial(base: WalkConfig, direction: str, magnitude_n: float, settings: PushSettings) -> PushTrial:
        assert base.name == "sP2-cP1" and direction == "forward" and base.velocity == (0.1, 0.0)
        return PushTrial(magnitude_n, magnitude_n <= 90.0, settings.duration_s, 0.9, 2, 0, 0.0)

    monkeypatch.setattr(cp, "push_trial", fake_trial)
    argv = ["cassie", "push", "--sagittal", "p2", "--coronal", "p1", "--direction", "forward"]
    argv += ["--velocity", "0.1", "0", "--step", "30", "--max", "120", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["max_survived_n"] == 90.0 and out["composition"] == "sP2-cP1" and not out["censored"]
    assert out["max_impulse_ns"] == pytest.approx(9.0)
    assert out["settings"]["duration_s"] == pytest.approx(5.0 + 0.1 + 3.0)


@pytest.mark.parametrize(
    "extra",
    [["--direction", "up"], ["--step", "50", "--max", "25"], ["--push-time", "1", "--command-time", "2"]],
)
def test_cli_push_bad_input_exits_2_with_one_line(
    extra: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    from hlip.cli import main

    try:
        code = main(["cassie", "push", *extra])
    except SystemExit as exc:  # argparse choices
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("hlip: error:")


class _Rounds(Inline):
    """The in-process executor, recording the items of every imap call (one call = one round)."""

    def __init__(self) -> None:
        self.rounds: list[list[cp.PushCase]] = []

    def imap_unordered(self, fn, items, timeout_s):  # type: ignore[no-untyped-def]
        self.rounds.append([case for _, case in items])
        outcomes = list(super().imap_unordered(fn, items, timeout_s))
        yield from reversed(outcomes)  # completion order need not be input order


def test_searches_run_as_sweep_cases_in_rounds(monkeypatch: pytest.MonkeyPatch) -> None:
    """run_push_searches: every trial is a PushCase through execute_case on the executor; each round
    holds the next trial of every unfinished search; the results equal the one-search-at-a-time
    bisection for each (thresholds 137 N forward, 60 N lateral, 400 N+ backward: censored)."""
    limits = {"forward": 137.0, "lateral": 60.0, "backward": 1e9}

    def fake_trial(base: WalkConfig, direction: str, magnitude_n: float, settings: PushSettings) -> PushTrial:
        ok = magnitude_n <= limits[direction]
        return PushTrial(magnitude_n, ok, 8.1 if ok else 5.5, 0.9, "ssp", "left", 0.0)

    monkeypatch.setattr(cp, "push_trial", fake_trial)
    settings = PushSettings(step_n=25.0, max_n=400.0)
    searches = [("p1", "p2", "forward"), ("p2", "p1", "lateral"), ("p2", "p2", "backward")]
    ex = _Rounds()
    results = cp.run_push_searches(searches, settings, ex)
    alone = [cp.max_survivable_push(sg, cr, d, settings) for sg, cr, d in searches]
    assert results == alone
    assert [r.max_survived_n for r in results] == [125.0, 50.0, 400.0]
    assert [r.censored for r in results] == [False, False, True]
    assert [len(r) for r in ex.rounds] == [3, 2, 2, 2, 2]  # the censored search ends after round 1
    assert all(isinstance(c, cp.PushCase) for r in ex.rounds for c in r)
    assert [c.magnitude_n for c in ex.rounds[0]] == [400.0, 400.0, 400.0]
    assert ex.rounds[1][0].base.name == "sP1-cP2" and ex.rounds[1][1].direction == "lateral"
    table = cp.run_push_table([("p1", "p2")], ["forward"], settings, executor=_Rounds())
    assert table == [cp.result_json(results[0])]


def test_a_failing_trial_ends_the_search_naming_it(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(base: WalkConfig, direction: str, magnitude_n: float, settings: PushSettings) -> PushTrial:
        raise ValueError("solver diverged")

    monkeypatch.setattr(cp, "push_trial", broken)
    with pytest.raises(RuntimeError, match=r"push trial sP1-cP2 lateral 400 N failed: ValueError: solver"):
        cp.max_survivable_push("p1", "p2", "lateral", PushSettings(step_n=25.0, max_n=400.0))


def test_trial_runner_is_a_case_runner() -> None:
    """TRIAL_RUNNER has what a sweep needs of a runner; its summary keys are PushTrial's fields."""
    r = cp.TRIAL_RUNNER
    assert r.config_type is cp.PushCase and isinstance(r.default_config(), cp.PushCase)
    assert r.summary_keys == r.default_keep == (
        "magnitude_n", "survived", "end_time_s", "min_pelvis_height_m", "domain_at_push",
        "stance_at_push", "wall_s",
    )  # fmt: skip
    assert r.status({"survived": True}) == "pass" and r.status({"survived": False}) == "fall"
