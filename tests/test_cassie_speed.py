"""Speed (issue 9, item 4): the level-hip leg-length rule (``planner.gait.leg_target="height"``,
docs/cassie.md *Speed*). Fast: the rule's geometry and its derivatives; slow: Cassie at 1.0 m/s
(sP2 fell there with the fixed-length legs) and backward at 0.6 m/s (drifted sideways)."""

from __future__ import annotations

import math

import pytest

from hlip.planner import level_hip_length


def _within(v: float, cmd: float) -> bool:
    """The envelope's tolerance per axis: max(0.05 m/s, 15 %)."""
    return abs(v - cmd) <= max(0.05, 0.15 * abs(cmd))


@pytest.mark.parametrize("v", [0.0, 0.4, 1.0])
def test_level_hip_target_is_the_distance_to_a_hip_at_constant_height(v: float) -> None:
    """A hip at height h moving at v (and accelerating at a) over a foot at the origin: the target
    with the constant profile L_p = h is the true hip-to-foot distance, and its rates are its time
    derivatives (central differences, 1e-6 relative)."""
    h, x0, a = 0.80, -0.25, 3.0

    def x(t: float) -> float:
        return x0 + v * t + 0.5 * a * t * t

    def dist(t: float) -> float:
        return math.hypot(h, x(t))

    for t in (0.0, 0.05, 0.1):
        length, Ld, Ldd = level_hip_length((h, 0.0, 0.0), x(t), v + a * t, a)
        assert length == pytest.approx(dist(t), rel=1e-12)
        dt = 1e-4
        assert Ld == pytest.approx((dist(t + dt) - dist(t - dt)) / (2 * dt), rel=1e-6, abs=1e-9)
        fd2 = (dist(t + dt) - 2 * dist(t) + dist(t - dt)) / dt**2
        assert Ldd == pytest.approx(fd2, rel=1e-5, abs=1e-6)


def test_level_hip_target_follows_a_moving_profile() -> None:
    """With a time-varying profile L_p(t) the target is sqrt(L_p(t)^2 + dx(t)^2) and its rates are
    the derivatives of that (finite differences); with dx = 0 it is the profile itself."""

    def lp(t: float) -> tuple[float, float, float]:
        return 0.84 + 0.02 * math.sin(9 * t), 0.18 * math.cos(9 * t), -1.62 * math.sin(9 * t)

    def dx(t: float) -> tuple[float, float, float]:
        return 0.3 - 0.9 * t, -0.9, 0.0

    def target(t: float) -> float:
        return level_hip_length(lp(t), *dx(t))[0]

    t, dt = 0.07, 1e-4
    length, Ld, Ldd = level_hip_length(lp(t), *dx(t))
    assert length == pytest.approx(math.hypot(lp(t)[0], dx(t)[0]), rel=1e-12)
    assert Ld == pytest.approx((target(t + dt) - target(t - dt)) / (2 * dt), rel=1e-6)
    assert Ldd == pytest.approx((target(t + dt) - 2 * length + target(t - dt)) / dt**2, rel=1e-4)
    assert level_hip_length(lp(t), 0.0, 0.0, 0.0) == pytest.approx(lp(t), rel=1e-12)


def test_level_hip_target_referred_to_a_pivot_keeps_the_height() -> None:
    """With the pivot dx_ref behind the foot point (Cassie's ankle, 4 cm behind the foot centre): the
    hip over the pivot gets the profile's length, and the hip height sqrt(L^2 - dx^2) is the same
    for every dx."""
    lp, c = 0.84, -0.04
    assert level_hip_length((lp, 0.0, 0.0), c, 0.0, 0.0, c)[0] == pytest.approx(lp, rel=1e-12)
    heights = [
        math.sqrt(level_hip_length((lp, 0.0, 0.0), dx, 0.0, 0.0, c)[0] ** 2 - dx**2)
        for dx in (-0.3, 0.0, 0.35)
    ]
    assert heights == pytest.approx([math.sqrt(lp**2 - c**2)] * 3, rel=1e-12)


def test_bad_leg_target_is_refused() -> None:
    """The config tree refuses an unknown value; a GaitParams built around it, the controller."""
    import dataclasses

    from hlip.config import set_dotted
    from hlip.errors import ConfigError, InvalidParameter
    from hlip.planner import GaitParams, PlannerConfig
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController, ControllerConfig

    with pytest.raises(ConfigError, match="leg_target"):
        set_dotted(PlannerConfig(), "gait.leg_target", "knee")
    pc = PlannerConfig(gait=dataclasses.replace(GaitParams(), leg_target="knee"))  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="leg_target"):
        CassieController(load_model(), ControllerConfig(planner=pc))


@pytest.mark.slow
@pytest.mark.parametrize(
    "horizon",
    [
        "auto",
        "realised",
    ],
)
def test_sp2_walks_at_one_metre_per_second_with_the_hip_level(horizon: str) -> None:
    """sP2-cP2 at (1.0, 0): with fixed-length legs the COM dropped 4.5 cm at the end of each long SSP,
    the DSP lost 0.1-0.24 m/s and the robot fell at 9.0 s. With ``leg_target="height"`` and the T_SSP
    horizon (``touchdown_time="auto"``): no fall, within tolerance ((0.940, 0.034) measured, last 2 s),
    the COM between 0.80 and 0.88 m over 6-10 s (before the fall: 0.75-0.99), torque saturation on
    0.35 % of the ticks (docs/cassie.md *Speed*). With the default realised horizon it drifted
    sideways ((0.942, +0.100)) until the touchdown depth and the late-drift feed-forward (*Speed*):
    (1.041, -0.031) measured. The controller's mechanism alone, so with the truth estimator (with the
    InEKF and noisy sensors, seed 0, the COM reached 0.891 m with the auto horizon)."""
    from hlip.config import set_dotted
    from hlip.sim.walk import WalkConfig, run_walk

    cfg = WalkConfig(sagittal="p2", coronal="p2", velocity=(1.0, 0.0))
    cfg = set_dotted(set_dotted(cfg, "estimator.name", "truth"), "estimator.sensors.mode", "ideal")
    log = run_walk(set_dotted(cfg, "planner.gait.touchdown_time", horizon))
    assert not log.fell()
    vx, vy = log.final_velocity(2.0)
    assert _within(vx, 1.0) and _within(vy, 0.0), (vx, vy)
    late = log.t >= 6.0
    z = log.com_position[late, 2]
    assert z.min() >= 0.80 and z.max() <= 0.88, (z.min(), z.max())
    assert log.saturation_fraction() < 0.01


@pytest.mark.slow
def test_backward_sp1_does_not_drift_sideways() -> None:
    """sP1-cP2 at (-0.6, 0): main drifted to vy = +0.066 (out of tolerance); with the level hip
    (-0.572, +0.022) measured, last 2 s."""
    from hlip.sim.walk import WalkConfig, run_walk

    log = run_walk(WalkConfig(sagittal="p1", coronal="p2", velocity=(-0.6, 0.0)))
    assert not log.fell()
    vx, vy = log.final_velocity(2.0)
    assert _within(vx, -0.6) and _within(vy, 0.0), (vx, vy)


TOUCHDOWN_DEPTH_M = -0.01  # planner.gait.swing_touchdown_height_m of docs/cassie.md *Speed*


def test_swing_target_reaches_the_floor_before_t_ssp() -> None:
    """The touchdown depth (``swing_touchdown_height_m`` = -0.01 m, docs/cassie.md *Speed*): the
    swing height target passes the touchdown rule's 2 mm before T_SSP, and so does a foot that
    stays up to 8 mm above it (the largest late-SSP height error measured, (g)); with the former
    target at the floor such a foot hovers past T_SSP at ``late_descent_m_s`` (the 0.375 s SSPs at
    1.0 m/s). The target crosses the floor moving down faster than the late descent."""
    import dataclasses

    from hlip.planner import GaitParams
    from hlip.planner.trajectories import swing_height_target

    gp = GaitParams()
    assert gp.swing_touchdown_height_m == TOUCHDOWN_DEPTH_M  # the default
    flat = dataclasses.replace(gp, swing_touchdown_height_m=0.0)
    T = gp.t_ssp_s
    z_T = swing_height_target(gp, T - 1e-9, 0.0)[0]
    assert z_T + 0.008 <= 0.002, z_T
    ts = [0.2 + k * 1e-4 for k in range(int((T - 0.2) / 1e-4))]
    crossing = next(t for t in ts if swing_height_target(gp, t, 0.0)[0] <= 0.0)
    assert crossing < T - 0.015, crossing
    assert -swing_height_target(gp, crossing, 0.0)[1] > 1.5 * gp.late_descent_m_s
    assert swing_height_target(flat, T - 1e-9, 0.0)[0] + 0.008 > 0.002  # at the floor: hovers


@pytest.mark.slow
def test_no_hover_at_one_metre_per_second_with_the_touchdown_depth() -> None:
    """sP2-cP2 at (1.0, 0) with ``swing_touchdown_height_m`` = -0.01 m alone (``step_rate_model =
    "hlip"``, the earlier rate): no SSP outlasts T_SSP by
    more than 5 ms (with the target at the floor two SSPs lasted 0.375 s and the step-width target
    ran on the current state while the foot hovered: 4 cm width error, vy +0.100), placement rms
    width <= 1 cm, within tolerance (measured (1.007, -0.019), width 0.40 cm, longest SSP 0.343 s)."""
    from hlip.config import set_dotted
    from hlip.sim.walk import WalkConfig, run_walk

    cfg = WalkConfig(sagittal="p2", coronal="p2", velocity=(1.0, 0.0))
    cfg = set_dotted(set_dotted(cfg, "estimator.name", "truth"), "estimator.sensors.mode", "ideal")
    cfg = set_dotted(cfg, "planner.gait.swing_touchdown_height_m", TOUCHDOWN_DEPTH_M)
    log = run_walk(set_dotted(cfg, "planner.gait.step_rate_model", "hlip"))  # the depth alone
    assert not log.fell()
    t_ssp = [e["t_ssp"] for e in log.steps if e["t"] >= 5.5]
    assert max(t_ssp) <= cfg.planner.gait.t_ssp_s + 0.005, t_ssp
    assert log.placement_error_rms()["step_width"] <= 0.01
    vx, vy = log.final_velocity(2.0)
    assert _within(vx, 1.0) and _within(vy, 0.0), (vx, vy)


def test_previous_late_drift_is_fed_forward_per_stance() -> None:
    """``step_rate_model="previous"``: the law target's rate over the last 0.15 s of an SSP (its
    first and last evaluation in that window), the median over the last 3 SSPs of a stance, is
    added to the step rows' rate on the next SSP of that stance, the other stance's untouched;
    samples before the window do not count, one odd SSP does not move the median, and a window
    shorter than 0.05 s is not measured."""
    import dataclasses

    import numpy as np

    from hlip.orbits import Stance
    from hlip.planner import GaitParams, PlannerConfig
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController, ControllerConfig

    gp = dataclasses.replace(GaitParams(), step_rate_model="previous")
    c = CassieController(load_model(), ControllerConfig(planner=PlannerConfig(gait=gp)))
    T = gp.t_ssp_s

    def fed(stance: Stance) -> np.ndarray:
        c.phases.stance = stance
        c._plan_rate[:] = 0.0
        c._late_drift_sample(0.01)  # before the window: only reads the rate
        return c._plan_rate.copy()

    def ssp(
        stance: Stance, rate_x: float, times: tuple[float, ...] = (0.05, T - 0.14, T - 0.07, T - 0.01)
    ) -> None:
        c.phases.stance = stance
        for ts in times:
            slope = 5.0 * rate_x if ts < T - 0.15 else rate_x  # the early sample lies off the late line
            c._plan_arr[0], c._plan_arr[1] = 0.40 + slope * ts, -0.25 + 0.03 * ts
            c._late_drift_sample(ts)
        c._late_drift_close()

    for _ in range(3):
        np.testing.assert_allclose(fed(Stance.LEFT), 0.0)  # fewer than 3 measured: nothing
        ssp(Stance.LEFT, -0.2)
    np.testing.assert_allclose(fed(Stance.LEFT), [-0.2, 0.03], atol=1e-12)
    np.testing.assert_allclose(fed(Stance.RIGHT), 0.0)
    ssp(Stance.LEFT, +5.0)  # one odd SSP: the median holds
    np.testing.assert_allclose(fed(Stance.LEFT), [-0.2, 0.03], atol=1e-12)
    for _ in range(2):
        ssp(Stance.LEFT, -0.1, (T - 0.03, T - 0.01))  # 20 ms windows: not measured
    np.testing.assert_allclose(fed(Stance.LEFT), [-0.2, 0.03], atol=1e-12)
    ssp(Stance.LEFT, -0.1)
    np.testing.assert_allclose(fed(Stance.LEFT), [-0.1, 0.03], atol=1e-12)  # median of 5, -0.1, -0.2


def test_late_drift_window_span_and_history_are_config_keys() -> None:
    """The three constants of ``step_rate_model="previous"`` are ``planner.gait`` keys that act:
    a 0.05 s window does not see a sample 0.10 s before T_SSP, a 0.01 s minimum span measures the
    20 ms windows the default ignores, and a history of 1 feeds one SSP's rate forward at once."""
    import dataclasses

    import numpy as np

    from hlip.orbits import Stance
    from hlip.planner import GaitParams, PlannerConfig
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController, ControllerConfig

    gp = dataclasses.replace(
        GaitParams(), late_drift_window_s=0.05, late_drift_min_span_s=0.01, late_drift_history=1
    )
    c = CassieController(load_model(), ControllerConfig(planner=PlannerConfig(gait=gp)))
    T = gp.t_ssp_s
    c.phases.stance = Stance.LEFT
    for ts, x in ((T - 0.10, 9.0), (T - 0.03, 0.40), (T - 0.01, 0.40 - 0.2 * 0.02)):
        c._plan_arr[0], c._plan_arr[1] = x, -0.25
        c._late_drift_sample(ts)
    c._late_drift_close()
    c._plan_rate[:] = 0.0
    c._late_drift_sample(0.01)
    # only the two samples inside the 0.05 s window, 20 ms apart, after one SSP
    np.testing.assert_allclose(c._plan_rate, [-0.2, 0.0], atol=1e-12)


@pytest.mark.slow
def test_placement_within_a_centimetre_at_one_metre_per_second() -> None:
    """sP1-cP1 at (1.0, 0) with the touchdown depth and ``step_rate_model="previous"`` (defaults):
    placement rms <= 1 cm on both axes (1.14 / 0.41 cm before them: the step rows
    lag the law's target, which drifts 1.5-4 cm shorter over the last 0.15 s of SSP), within
    tolerance (last 2 s)."""
    from hlip.config import set_dotted
    from hlip.sim.walk import WalkConfig, run_walk

    cfg = WalkConfig(sagittal="p1", coronal="p1", velocity=(1.0, 0.0))
    cfg = set_dotted(set_dotted(cfg, "estimator.name", "truth"), "estimator.sensors.mode", "ideal")
    cfg = set_dotted(cfg, "planner.gait.swing_touchdown_height_m", TOUCHDOWN_DEPTH_M)
    log = run_walk(set_dotted(cfg, "planner.gait.step_rate_model", "previous"))
    assert not log.fell()
    p = log.placement_error_rms()
    assert p["step_length"] <= 0.01 and p["step_width"] <= 0.01, p
    vx, vy = log.final_velocity(2.0)
    assert _within(vx, 1.0) and _within(vy, 0.0), (vx, vy)
