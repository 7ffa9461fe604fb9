"""The estimator seam: ``estimator.name`` / ``estimator.sensors.*`` in the config tree and on the
CLI, ``make_estimator(config, backend)``, the ``inekf`` estimator in the loop and its JSON scores."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
from numpy.typing import ArrayLike

from hlip.cli import main
from hlip.robots.cassie.closed_chain import MEASURED_JOINTS
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import SensorConfig
from hlip.robots.observation import Command, Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import EstimatorConfig, InekfEstimator, TruthEstimator, make_estimator
from hlip.sim.loop import LoopHooks, run_loop

SCHEMA = Path(__file__).resolve().parents[1] / "docs" / "schemas" / "cassie-walk.schema.json"


def test_defaults_are_the_robots_view_inekf_and_noisy(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["cassie", "walk", "--print-config"]) == 0
    est = json.loads(capsys.readouterr().out)["estimator"]
    assert (est["name"], est["sensors"]["mode"], est["sensors"]["seed"]) == ("inekf", "noisy", 0)
    argv = ["cassie", "walk", "--estimator", "truth", "--sensors", "ideal"]
    assert main([*argv, "--set", "estimator.sensors.seed=3", "--print-config"]) == 0
    est = json.loads(capsys.readouterr().out)["estimator"]
    assert (est["name"], est["sensors"]["mode"], est["sensors"]["seed"]) == ("truth", "ideal", 3)


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--estimator", "ekf"], "'ekf'"),
        (["--sensors", "perfect"], "'perfect'"),
        (["--set", "estimator.name=ekf"], "'truth', 'inekf'"),
    ],
)
def test_bad_estimator_input_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str
) -> None:
    try:
        code = main(["cassie", "walk", *argv, "--print-config"])
    except SystemExit as exc:  # argparse's choices end in the parser's error()
        code = exc.code  # type: ignore[assignment]
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("hlip: error: ") and err.count("\n") == 1 and fragment in err, err


def test_the_default_node_makes_the_inekf_and_truth_passes_the_sample_through() -> None:
    backend = MujocoBackend(load_model())
    assert isinstance(make_estimator(EstimatorConfig(), backend), InekfEstimator)
    est = make_estimator(EstimatorConfig(name="truth"), backend)
    assert isinstance(est, TruthEstimator)
    first = backend.reset()
    assert est.reset(first) is first and est.update(first) is first


class _NaNSampleBackend(MujocoBackend):
    """The backend whose sample (``step``'s observation) is all NaN: joints and velocity."""

    def step(self, torques_nm: ArrayLike) -> Observation:
        o = super().step(torques_nm)
        return dataclasses.replace(
            o,
            q_joints_rad=np.full_like(o.q_joints_rad, np.nan),
            qd_joints_rad_s=np.full_like(o.qd_joints_rad_s, np.nan),
            v_pelvis_in_world_m_s=np.full(3, np.nan),
        )


def test_inekf_reads_the_backend_not_the_sample() -> None:
    """Standing 0.3 s with ideal sensors behind the seam: the measured joints are the simulator's,
    the velocity is estimated within 0.02 m/s, and a sample whose every field is NaN changes nothing
    (the estimator reads sensordata and the applied command from the backend)."""
    model = load_model()
    ctl_cfg = ControllerConfig(stand_time_s=10.0)
    runs = []
    for poison in (False, True):
        backend = _NaNSampleBackend(model) if poison else MujocoBackend(model)
        est = make_estimator(EstimatorConfig(name="inekf", sensors=SensorConfig(mode="ideal")), backend)
        assert isinstance(est, InekfEstimator)
        before: list[np.ndarray] = []  # qpos before the last step: what its sensordata sampled

        def on_tick(
            i: int, o: Observation, c: Command, info: Any, b: list[np.ndarray] = before, bk: Any = backend
        ) -> None:
            b[:] = [bk.data.qpos.copy()]

        _, obs = run_loop(backend, est, CassieController(model, ctl_cfg), 600, LoopHooks(on_tick=on_tick))
        runs.append((obs, backend.data.qpos.copy(), backend.data.qvel.copy(), before[0]))
    (obs, qpos, qvel, sampled), (obs_p, qpos_p, _, _) = runs
    assert np.array_equal(qpos, qpos_p) and np.array_equal(
        obs.v_pelvis_in_world_m_s, obs_p.v_pelvis_in_world_m_s
    )
    assert float(np.linalg.norm(obs.v_pelvis_in_world_m_s - qvel[0:3])) < 0.02
    idx = [
        model.jnt_qposadr[model.joint(f"{s}-{j}").id] - 7 for s in ("left", "right") for j in MEASURED_JOINTS
    ]
    np.testing.assert_allclose(obs.q_joints_rad[idx], sampled[7:][idx], atol=1e-9)


def test_walk_json_carries_the_estimator_scores(capsys: pytest.CaptureFixture[str]) -> None:
    """2 s with noisy sensors and the InEKF in the loop: the JSON validates, names the estimator,
    and its scores are those of a working filter (velocity rms < 0.03 m/s, every step detected
    within 5 ms)."""
    argv = ["cassie", "walk", "--velocity", "0.2", "0", "--duration", "2", "--json"]
    assert main([*argv, "--estimator", "inekf", "--sensors", "noisy"]) == 0
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, json.loads(SCHEMA.read_text()), cls=jsonschema.Draft202012Validator)
    e, td = doc["estimator"], doc["touchdown"]
    assert (e["kind"], e["sensors"]) == ("inekf", "noisy") and not doc["fell"]
    assert (
        e["velocity_rms_error_m_s"] < 0.03 and abs(e["yaw_drift_rad"]) < 0.01 and e["position_drift_m"] < 0.05
    )
    assert td["steps"] >= 2 and td["detected"] == td["steps"] and td["max_delay_ms"] <= 5.0
    assert doc["config"]["estimator"]["name"] == "inekf"
