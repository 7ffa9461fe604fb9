"""Cassie's estimation stack running alongside the truth-fed controller: the uneven-ground scene, the
open-loop evaluation (velocity error, drift, touchdown delays against MuJoCo's contacts)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hlip.errors import InvalidParameter
from hlip.experiments.estimation import EstimationEval, evaluate
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.terrain import TerrainConfig, uneven_ground_model
from hlip.sim.walk import WalkConfig


def test_uneven_ground_adds_boxes_to_the_scene_only() -> None:
    flat = load_model()
    m, tops = uneven_ground_model(TerrainConfig(max_step_m=0.05, seed=2))
    assert (m.nq, m.nv, m.nu, m.nbody, m.njnt, m.nsensor, m.neq) == (
        flat.nq, flat.nv, flat.nu, flat.nbody, flat.njnt, flat.nsensor, flat.neq,
    )  # fmt: skip
    assert np.array_equal(m.body_mass, flat.body_mass)
    assert np.array_equal(m.jnt_stiffness, flat.jnt_stiffness)
    assert max(abs(t) for t in tops) <= 0.05 and max(tops) - min(tops) > 0.05
    new = [g for g in range(m.ngeom) if m.geom(g).name.startswith("terrain-")]
    assert len(new) == len(tops) + 1 and all(m.geom_bodyid[g] == 0 for g in new)
    # each tile's top is at its drawn height
    for i, top in enumerate(tops):
        g = m.geom(f"terrain-tile-{i}")
        assert abs(g.pos[2] + g.size[2] - top) < 1e-12
    with pytest.raises(InvalidParameter, match="max_step_m"):
        TerrainConfig(max_step_m=0.0)


def test_contact_config_errors() -> None:
    with pytest.raises(InvalidParameter, match="load_off_weight"):
        ContactConfig(load_on_weight=0.1, load_off_weight=0.2)


def _check_touchdowns(td: dict, min_within: float, max_missed: int, min_delay_ms: float = -20.0) -> None:
    assert td["steps"] >= 4
    assert len(td["missed"]) <= max_missed, td["missed"]
    assert td["within_5ms"] >= min_within * td["steps"], td["delays_ms"]
    assert min(td["delays_ms"]) >= min_delay_ms, td["delays_ms"]


def test_noisy_walk_with_the_estimator_in_the_loop() -> None:
    """4 s (stand, step in place, sP1-cP2 at 0.2 m/s from 2 s), the controller reading the
    estimator's observation (noisy sensors, reconstructed passive joints, InEKF orientation and
    velocity): no fall, velocity rms error <= 0.05 m/s (measured 0.005), yaw drift < 0.01 rad, every
    step's touchdown detected (within 20 ms), at least half within 5 ms of MuJoCo's first foot
    contact (measured 5 and 6 of 7 in two runs: the first steps after standing are light touches
    detected 8-10 ms late; runs differ slightly because the controller's QP is not bit-reproducible
    on this branch)."""
    walk = WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0), duration=4.0, command_time=2.0)
    rep = evaluate(EstimationEval(walk=walk, closed_loop=True))
    assert not rep.fell
    assert rep.velocity_rms_error_m_s <= 0.05
    assert abs(rep.yaw_drift_rad) < 0.01
    assert rep.position_drift_m < 0.1
    _check_touchdowns(rep.touchdown, 0.5, 0)
    assert rep.config["estimator"]["sensors"]["mode"] == "noisy" and rep.config["closed_loop"]
    js = rep.to_json()
    assert js["estimator"]["kind"] == "inekf" and js["estimator"]["yaw_drift_rad"] == rep.yaw_drift_rad
    assert {"detected", "mean_delay_ms", "max_delay_ms"} <= set(js["touchdown"])


@pytest.mark.slow
def test_touchdown_on_uneven_ground() -> None:
    """10 s walk over +-5 cm tiles (tile seed 0) with the estimator in the loop (noisy sensors, the
    momentum-observer detector, the default ``estimator.contact.method``; the controller's domain
    switch reads the detector's contact through the observation, and neither knows the ground's
    height): no fall, every step detected within 5 ms of MuJoCo's first foot contact and none before
    it, none missed, no touchdown in a true swing phase (the issue's acceptance on this seed); the
    velocity estimate within 0.05 m/s rms. Measured (branch tiles5): 23 of 23 within 5 ms (1.5-4.0
    ms), 0 in a swing, 0.0060 m/s; after issue 12's tenth round 22 of 22 (max 3.5 ms). Other tile
    seeds change outcome with rounding-level changes (seeds 2 and 3 now fall; docs/estimation.md):
    not asserted."""
    walk = WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0), duration=10.0, stop_on_fall=True)
    rep = evaluate(EstimationEval(walk=walk, terrain=TerrainConfig(), closed_loop=True))
    assert not rep.fell
    assert rep.velocity_rms_error_m_s <= 0.05
    assert rep.config["estimator"]["contact"]["method"] == "momentum"
    _check_touchdowns(rep.touchdown, 1.0, 0, min_delay_ms=0.0)
    assert rep.touchdown["steps"] >= 20
    assert rep.touchdown["false_in_swing"] == 0, rep.touchdown


def test_touchdown_scorer_stances_swing_and_glancing_touches() -> None:
    """``match_touchdowns`` on a synthetic contact history (0.5 ms ticks, one foot; the other never
    touches): a step at 0.2 s whose first contact is a 1.5 ms glance followed by 10 ms of air, then
    a stance to 0.6 s with a 5 ms bounce at 0.3 s; a second step at 0.8 s. The detector: touchdown
    at 0.2135 s (13.5 ms late), a lift-off inside the bounce and a re-touchdown after it, lift-off
    at 0.6 s, a false touchdown at 0.7 s in the swing, a touchdown 2 ms after the second step."""
    from hlip.sim.estimators.evaluation import match_touchdowns

    dt = 5e-4
    t = np.arange(2000) * dt
    truth = np.zeros((t.size, 2), bool)
    det = np.zeros((t.size, 2), bool)

    def span(a: np.ndarray, t0: float, t1: float, value: bool = True) -> None:
        a[round(t0 / dt) : round(t1 / dt), 0] = value

    span(truth, 0.2, 0.2015)  # glance
    span(truth, 0.2115, 0.6)
    span(truth, 0.3, 0.305, False)  # bounce
    span(truth, 0.8, 1.0)
    span(det, 0.2135, 0.6)
    span(det, 0.302, 0.304, False)  # lift-off inside the stance, re-touchdown 2 ms later
    span(det, 0.7, 0.72)  # in the swing
    span(det, 0.802, 1.0)
    r = match_touchdowns(t, truth, det, min_air_s=0.1, window_s=0.02, t_min=0.1)
    assert r["steps"] == 2 and r["detected"] == 2 and not r["missed"]
    assert r["within_5ms"] == 1 and r["delays_ms"] == [13.5, 2.0]
    assert r["false_touchdowns"] == 2  # the re-touchdown and the one in the swing
    assert r["false_in_swing"] == 1 and r["liftoffs_in_stance"] == 1
    (late,) = r["late"]
    assert late["leg"] == 0 and late["t"] == pytest.approx(0.2)
    assert late["delay_ms"] == pytest.approx(13.5) and late["first_contact_ms"] == pytest.approx(1.5)


def test_estimator_observation_matches_the_simulator_with_ideal_sensors() -> None:
    """With ideal sensors the estimator's joint angles are the simulator's (measured ones exactly,
    passive ones up to the soft-loop violation) and its velocity error stays small while standing."""
    from hlip.robots.cassie.sensors import SensorConfig
    from hlip.sim.backend import MujocoBackend
    from hlip.sim.estimators.cassie_inekf import CassieEstimator
    from hlip.sim.estimators.config import EstimatorConfig

    m = load_model()
    b = MujocoBackend(m)
    b.reset()
    d = b.data
    mujoco.mj_forward(m, d)
    est = CassieEstimator(m, EstimatorConfig(sensors=SensorConfig(mode="ideal")), d, d.qpos[0:3].copy())
    qpos_prev = d.qpos.copy()
    obs = None
    for _ in range(400):
        qpos_prev = d.qpos.copy()
        mujoco.mj_step(m, d)
        obs = est.tick(d, np.zeros(m.nu))
    assert obs is not None
    meas = est.chain.meas_qadr
    # sensordata after mj_step is the sample of the state the step started from
    assert np.allclose(obs.q_joints_rad[meas - 7], qpos_prev[meas], atol=1e-9)
    assert np.linalg.norm(obs.v_pelvis_in_world_m_s - d.qvel[0:3]) < 0.02


def test_harness_command_line_passes_its_options(capsys: pytest.CaptureFixture[str]) -> None:
    """``python -m hlip.experiments.estimation``: the flags reach the run's recorded config."""
    import json

    from hlip.experiments.estimation import main

    assert main(["--duration", "0.3", "--closed-loop", "--sensors", "ideal", "--seed", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["config"]["closed_loop"] is True
    assert out["config"]["estimator"]["sensors"] == {
        "mode": "ideal",
        "seed": 4,
        "velocity_filter_accel_density": 60.0,
    }
    assert out["estimator"]["sensors"] == "ideal" and out["duration_s"] == pytest.approx(0.3, abs=1e-3)


def test_loop_model_is_a_validated_config_choice() -> None:
    """``estimator.loops``: "compliant" (default) or "rigid"; anything else names the valid values."""
    from hlip.sim.estimators.config import EstimatorConfig

    assert EstimatorConfig().loops == "compliant"
    with pytest.raises(InvalidParameter, match="'compliant' or 'rigid'"):
        EstimatorConfig(loops="soft")  # type: ignore[arg-type]


@pytest.mark.slow
def test_gait_3_keeps_its_lateral_speed_with_the_estimator_in_the_loop() -> None:
    """Seed gait 3 (sP2-cP2, (-0.25, -0.25) m/s, 10 s) through ``run_walk`` with noisy sensors and the
    InEKF in the loop: no fall and the final velocity (simulator truth, whole strides of the last 2 s)
    within ``max(0.05, 0.15 |v|)`` per axis. With the rigid loop reconstruction the controller saw
    heel springs 0.038 rad rms off the simulator's and vy ended at -0.190 (docs/estimation.md);
    measured with the compliant loops: (-0.242, -0.253)."""
    from hlip.robots.cassie.sensors import SensorConfig
    from hlip.sim.estimators.config import EstimatorConfig
    from hlip.sim.walk import run_walk

    v = (-0.25, -0.25)
    cfg = WalkConfig(
        sagittal="p2",
        coronal="p2",
        velocity=v,
        duration=10.0,
        estimator=EstimatorConfig(name="inekf", sensors=SensorConfig(mode="noisy")),
    )
    log = run_walk(cfg)
    assert not log.fell()
    final = log.final_velocity()
    for axis in range(2):
        assert abs(final[axis] - v[axis]) <= max(0.05, 0.15 * abs(v[axis])), final
