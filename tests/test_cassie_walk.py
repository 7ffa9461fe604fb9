"""Walking runs: a short stand + step-in-place run, the WalkLog API, and (slow) the four compositions."""

from __future__ import annotations

import functools
import itertools
import json

import numpy as np
import pytest

from hlip.config import dumps, from_dict
from hlip.domain import Domain
from hlip.errors import InvalidParameter
from hlip.planner import PlannerConfig
from hlip.sim.walk import FALL_HEIGHT_M, Push, WalkConfig, WalkLog, effective_gait, run_walk

SUMMARY_KEYS = {
    "fell",
    "final_velocity",
    "steps",
    "max_torque_ratio",
    "controller_ms",
    "realtime_factor",
    "pelvis_height_min",
}


@pytest.fixture(scope="module")
def short_log() -> WalkLog:
    # stand until 1 s, then step in place (the command at 3.5 s is never reached)
    return run_walk(WalkConfig(duration=2.6))


def test_short_run_stands_and_steps_in_place(short_log: WalkLog) -> None:
    log = short_log
    s = log.summary()
    assert s.keys() >= SUMMARY_KEYS
    assert not s["fell"]
    assert s["pelvis_height_min"] > 0.85  # standing height ~0.95 m
    assert np.all(log.domain[log.t < 1.0] == Domain.STAND)
    assert np.any(log.domain == Domain.SSP) and np.any(log.domain == Domain.DSP)
    assert len(s["steps"]) >= 3
    for e in s["steps"]:
        assert 0.25 < e["t_ssp"] < 0.5 and 0.04 < e["t_dsp"] < 0.06
        # stepping in place: the feet alternate sides (the width's bound: the next test)
        assert abs(e["step_width"]) > 0.08
        assert abs(e["step_length"]) < 0.2
    # alternating stance legs
    stances = [e["stance"] for e in s["steps"]]
    assert set(stances) <= {"left", "right"} and all(a != b for a, b in itertools.pairwise(stances))
    # the summary records the resolved config tree it ran with
    assert from_dict(WalkConfig, s["config"]) == log.config and len(s["config_hash"]) == 16
    assert np.all(log.clf_value[log.t > 1.0] >= 0.0) and np.any(log.clf_value > 0.0)  # V of each tick
    # still in the start-up transient of stepping in place (a few steps): bounded, not yet converged
    assert abs(s["final_velocity"][0]) < 0.25 and abs(s["final_velocity"][1]) < 0.25
    assert 0.0 < s["max_torque_ratio"] <= 1.0 + 1e-9
    assert s["qp_failures"] <= 5
    assert s["controller_ms"]["median"] > 0


def test_short_run_places_the_swing_foot_where_commanded(short_log: WalkLog) -> None:
    """Realised step at touchdown vs the commanded one (docs/cassie.md, *Phase-robust foot placement*):
    within 1.5 cm here (measured 1.5 / 1.1 cm max in y / x; 4.1 / 2.1 cm with the COM velocity and no
    step-rate feed-forward)."""
    for e in short_log.steps:
        assert abs(e["step_width_td"] - e["desired_step_width"]) < 0.025, e
        assert abs(e["step_length_td"] - e["desired_step_length"]) < 0.02, e


def test_walklog_save_load_roundtrip(short_log: WalkLog, tmp_path) -> None:
    path = short_log.save(tmp_path / "run")
    assert path.suffix == ".npz" and path.with_suffix(".json").is_file()
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["config"]["sagittal"] == "p2"
    log2 = WalkLog.load(path)
    assert log2.config == short_log.config
    np.testing.assert_array_equal(log2.qpos, short_log.qpos)
    np.testing.assert_array_equal(log2.domain, short_log.domain)
    assert log2.steps == short_log.steps
    assert log2.summary()["final_velocity"] == short_log.summary()["final_velocity"]


def test_walkconfig_validates() -> None:
    with pytest.raises(InvalidParameter):
        WalkConfig(sagittal="p3")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter):
        WalkConfig(velocity=(2.0, 0.0))
    with pytest.raises(InvalidParameter):
        WalkConfig(duration=-1.0)
    with pytest.raises(InvalidParameter):
        PlannerConfig(gait_source="simple", gait_timing="aslip")  # the aSLIP timing needs the aSLIP gait
    with pytest.raises(InvalidParameter):
        PlannerConfig(gait_source="other")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter):
        PlannerConfig(velocity_estimate="imu")  # type: ignore[arg-type]
    assert WalkConfig(sagittal="p1", coronal="p2").name == "sP1-cP2"
    cfg = WalkConfig(velocity=(0.1, -0.2))
    assert from_dict(WalkConfig, json.loads(dumps(cfg))) == cfg


def test_aslip_gait_profile_maps_onto_cassie_leg() -> None:
    """gait_source="aslip": the stance / DSP leg lengths vary around Cassie's L0 as the aSLIP gait's do
    around their mean; gait_timing="aslip" takes T_SSP / T_DSP from the gait (z0 stays Cassie's)."""
    gp, prof = effective_gait(WalkConfig(planner=PlannerConfig(gait_source="aslip")))
    assert prof is not None and gp == WalkConfig().planner.gait
    L0 = gp.leg_length_m
    ts = np.linspace(0.0, gp.t_ssp_s, 50)
    L = np.array([prof.stance(gp, t)[0] for t in ts])
    assert np.all(np.abs(L - L0) < 0.05) and np.ptp(L) > 1e-3  # follows the gait, not a constant
    assert abs(np.trapezoid(L, ts) / gp.t_ssp_s - L0) < 0.005  # mean preserved (offset map)
    trail, lead = prof.dsp(gp, 0.0)
    # continuity: the DSP trailing leg starts where the SSP stance leg ends
    assert trail[0] == pytest.approx(prof.stance(gp, gp.t_ssp_s)[0], abs=1e-9)
    assert abs(lead[0] - L0) < 0.05
    gp2, _ = effective_gait(WalkConfig(planner=PlannerConfig(gait_source="aslip", gait_timing="aslip")))
    assert 0.25 < gp2.t_ssp_s < 0.35 and 0.0 < gp2.t_dsp_s < 0.05 and gp2.z0_m == gp.z0_m
    simple = WalkConfig(planner=PlannerConfig(gait_source="simple"))
    assert effective_gait(simple) == (WalkConfig().planner.gait, None)
    assert WalkConfig().planner.gait_source == "aslip"  # the default: the optimized gait's leg lengths


def _within(v: float, target: float) -> bool:
    return abs(v - target) <= max(0.05, 0.15 * abs(target))


# The seed's four gaits (Fig. 6) with all four compositions: (1) and (2) as in the seed, (3) and (4)
# our choice (docs/cassie.md).
GAIT3 = ("p2", "p2", (-0.25, -0.25))
GAITS = [
    ("p1", "p2", (0.2, 0.0)),
    ("p2", "p1", (0.0, 0.2)),
    GAIT3,
    ("p1", "p1", (0.25, -0.15)),
]


@functools.cache
def _run(sagittal: str, coronal: str, velocity: tuple[float, float]) -> WalkLog:
    return run_walk(WalkConfig(sagittal=sagittal, coronal=coronal, velocity=velocity, duration=10.0))  # type: ignore[arg-type]


@pytest.mark.slow
@pytest.mark.parametrize(("sagittal", "coronal", "velocity"), GAITS)
def test_composition_reaches_commanded_velocity(sagittal, coronal, velocity) -> None:
    """No fall, torques within limits, and the final velocity (stride-trimmed mean over the last 2 s)
    within max(0.05 m/s, 15 %) of the command on both axes."""
    log = _run(sagittal, coronal, velocity)
    s = log.summary()
    assert not s["fell"], s
    assert s["pelvis_height_min"] > FALL_HEIGHT_M + 0.2
    vx, vy = s["final_velocity"]
    assert _within(vx, velocity[0]) and _within(vy, velocity[1]), (s["final_velocity"], velocity)
    assert s["max_torque_ratio"] <= 1.0 + 1e-9
    # the model-error compensation is active and bounded (a few cm at most)
    corr = [abs(e["correction_y"]) for e in s["steps"][-6:]]
    assert max(corr) < 0.1


@pytest.mark.slow
@pytest.mark.parametrize(("sagittal", "coronal", "velocity"), GAITS)
def test_composition_stays_converged(sagittal, coronal, velocity) -> None:
    """The stride-trimmed mean over the last 4 s (6-10 s) agrees with the command too."""
    log = _run(sagittal, coronal, velocity)
    vx4, vy4 = log.final_velocity(window_s=4.0)
    assert _within(vx4, velocity[0]) and _within(vy4, velocity[1]), ((vx4, vy4), velocity)


@pytest.mark.slow
def test_diagonal_gait_places_the_swing_foot_where_commanded() -> None:
    """Gait (3), 5-10 s: rms placement error at touchdown (realised minus commanded step) below 1 cm
    per axis (measured 0.5 cm; 1.5 / 1.4 cm in y / x with the COM velocity and no step-rate
    feed-forward, the source of the earlier +-0.08 m/s stride scatter)."""
    log = _run(*GAIT3)
    ev = [e for e in log.steps if e["t"] > 5.0]
    dy = np.array([e["step_width_td"] - e["desired_step_width"] for e in ev])
    dx = np.array([e["step_length_td"] - e["desired_step_length"] for e in ev])
    assert len(ev) >= 10
    assert np.sqrt(np.mean(dy**2)) < 0.01 and np.sqrt(np.mean(dx**2)) < 0.01, (dy, dx)


@pytest.mark.slow
@pytest.mark.parametrize(("sagittal", "coronal", "velocity"), GAITS)
def test_placement_within_1cm_per_composition(sagittal, coronal, velocity) -> None:
    """Issue 9: touchdown placement error rms (realised step minus the step target the QP tracked,
    from command_time + 2 s) <= 1 cm in length and width on every composition at its seed command
    (measured 0.2-0.7 cm; cP1 was 5.1-5.3 cm in width with the virtual-point law)."""
    p = _run(sagittal, coronal, velocity).placement_error_rms()
    assert p["step_length"] <= 0.01 and p["step_width"] <= 0.01, p


@pytest.mark.slow
def test_lateral_command_and_its_mirror_walk_alike() -> None:
    """Issue 9 mirror check: sP2-cP1 at (0, +0.2) and at its mirror (0, -0.2) both walk, within
    tolerance, with mirrored results (vx, vy) vs (vx, -vy) within 0.03 m/s on the last 2 s and 4 s
    (measured with first_stance="command-side": 0.000 / 0.001 and 0.000 / 0.001 m/s; with the left
    leg first for both, 0.013 / 0.012 and 0.012 / 0.003; docs/cassie.md, *Mirror symmetry*)."""
    sagittal, coronal, velocity = GAITS[1]
    a = _run(sagittal, coronal, velocity)
    b = _run(sagittal, coronal, (velocity[0], -velocity[1]))
    assert not a.fell() and not b.fell()
    for window in (2.0, 4.0):
        (ax, ay), (bx, by) = a.final_velocity(window), b.final_velocity(window)
        assert _within(by, -velocity[1]) and _within(bx, velocity[0]), (window, bx, by)
        assert abs(ax - bx) <= 0.03 and abs(ay + by) <= 0.03, (window, (ax, ay), (bx, by))


@functools.cache
def _run_at(command_time: float) -> WalkLog:
    sagittal, coronal, velocity = GAIT3
    cfg = WalkConfig(sagittal=sagittal, coronal=coronal, velocity=velocity, command_time=command_time)  # type: ignore[arg-type]
    return run_walk(cfg)


@pytest.mark.slow
@pytest.mark.parametrize("command_time", [3.4, 3.6])
def test_diagonal_gait_is_robust_to_the_command_time(command_time: float) -> None:
    """Gait (3), the most sensitive one, with the command moved by -+0.1 s (the 10 s run kept): no
    fall, torques within limits, and both the last 2 s and the last 4 s within tolerance."""
    log = _run_at(command_time)
    s = log.summary()
    assert not s["fell"], s
    assert s["max_torque_ratio"] <= 1.0 + 1e-9
    velocity = GAIT3[2]
    for window in (2.0, 4.0):
        vx, vy = log.final_velocity(window_s=window)
        assert _within(vx, velocity[0]) and _within(vy, velocity[1]), (window, (vx, vy), velocity)


def test_fall_is_detected_at_every_tick_not_only_logged_rows() -> None:
    """A hard lateral shove while standing knocks Cassie over: the run records the first tick with
    the pelvis below FALL_HEIGHT_M (the logged rows may stop just above it) and reports the fall."""
    cfg = WalkConfig(
        sagittal="p1",
        coronal="p2",
        velocity=(0.0, 0.0),
        duration=2.5,
        pushes=(Push(t_s=0.5, duration_s=0.1, force_n=(0.0, 2500.0, 0.0)),),
    )
    log = run_walk(cfg)
    assert log.fall_time_s is not None and 0.5 < log.fall_time_s < 2.5
    assert log.fell() and log.summary()["fell"]
    assert log.t[-1] <= log.fall_time_s + 1e-9  # stop_on_fall ends the run at that tick
    assert log.pelvis_height.min() >= FALL_HEIGHT_M - 0.05


def test_stepping_in_place_settles_to_the_nominal_width() -> None:
    """Stepping in place from standing, 6.5 s: the start-up transient widens the steps (with the
    touchdown depth, swing_touchdown_height_m = -0.01, docs/cassie.md *Speed*: 0.40-0.42 m over steps
    4-8; with the target at the floor it stayed 0.24-0.26 m), then every step after 6 s is within
    0.26 m (measured 0.20-0.23; nominal 0.22 m). The transient is a known cost, bounded here."""
    log = run_walk(WalkConfig(duration=6.5))
    assert not log.fell()
    steps = log.summary()["steps"]
    assert max(abs(e["step_width"]) for e in steps) < 0.45
    late = [abs(e["step_width"]) for e in steps if e["t"] > 6.0]
    assert late and max(late) < 0.26, late
