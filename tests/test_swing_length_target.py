"""The swing leg length target that puts the foot at its height (``swing_length_target``): with
``full`` its second derivative is the exact one along the motion (docs/cassie.md, issue 9 (f))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hlip.planner import swing_length_target


def _motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float, float]:
    """A foot swinging forward and outward relative to the hip (d, v, a) while the height target falls
    (dv = hip height above the stance foot minus the target, its rate, the target's acceleration)."""
    d = np.array([-0.25 + 0.5 * t / 0.35 + 0.3 * math.sin(9 * t), 0.15 + 0.4 * t * t])
    v = np.array([0.5 / 0.35 + 2.7 * math.cos(9 * t), 0.8 * t])
    a = np.array([-24.3 * math.sin(9 * t), 0.8])
    z = 0.12 * math.sin(math.pi * t / 0.35) ** 2  # the height target
    w = math.pi / 0.35
    dz = 0.12 * w * math.sin(2 * w * t)
    ddz = 0.24 * w * w * math.cos(2 * w * t)
    return d, v, a, 0.82 - z, -dz, ddz


def _length(t: float) -> float:
    d, _, _, dv, _, _ = _motion(t)
    return math.sqrt(float(d @ d) + dv * dv)


@pytest.mark.parametrize("t", [0.05, 0.12, 0.2, 0.3])
def test_full_feedforward_is_the_exact_second_derivative(t: float) -> None:
    """``full``: Ldot and Lddot match central differences of L(t) to 1e-5 / 1e-3 (h = 1e-4 s); the
    height-only feed-forward misses Lddot by the curvature and horizontal-acceleration terms (> 1 m/s^2
    on this motion, the size that made the foot land ~20 ms off T_SSP on Cassie at speed)."""
    d, v, a, dv, dvr, ddz = _motion(t)
    L, Ld, Ldd = swing_length_target((d[0], d[1]), (v[0], v[1]), (a[0], a[1]), dv, dvr, ddz, True)
    h = 1e-4
    assert abs(L - _length(t)) < 1e-12
    assert Ld == pytest.approx((_length(t + h) - _length(t - h)) / (2 * h), abs=1e-5)
    fd2 = (_length(t + h) - 2 * _length(t) + _length(t - h)) / h**2
    assert Ldd == pytest.approx(fd2, abs=1e-3)
    _, Ld0, Ldd0 = swing_length_target((d[0], d[1]), (v[0], v[1]), (a[0], a[1]), dv, dvr, ddz, False)
    assert Ld0 == Ld
    assert abs(Ldd0 - fd2) > 1.0, (Ldd0, fd2)


@pytest.mark.slow
def test_forward_diagonal_on_cassie_with_the_full_feedforward() -> None:
    """sP1-cP2 (0.6, 0.2), ``swing_length_ff="full"``, with the truth estimator (the controller's option
    alone; with the InEKF and noisy sensors (0.584, 0.270)): within tolerance on the last 2 s,
    placement within 1 cm, both stances' SSPs within 15 ms
    of T_SSP on average. Measured (0.579, 0.206), SSPs 0.347 / 0.361 s (one 0.383 s); with the
    height-only feed-forward (0.507, 0.087), SSPs 0.330 / 0.361 s (docs/cassie.md, issue 9 (f)). With
    the swing height target at the floor at T_SSP (``swing_touchdown_height_m = 0``, the default of
    then): the default's 1 cm below the floor lands the foot ~25 ms before T_SSP by design (*Speed*)."""
    from hlip.config import set_dotted
    from hlip.sim.walk import WalkConfig, run_walk

    cfg = WalkConfig(sagittal="p1", coronal="p2", velocity=(0.6, 0.2))
    cfg = set_dotted(cfg, "planner.gait.swing_touchdown_height_m", 0.0)
    cfg = set_dotted(set_dotted(cfg, "estimator.name", "truth"), "estimator.sensors.mode", "ideal")
    log = run_walk(set_dotted(cfg, "planner.gait.swing_length_ff", "full"))
    assert not log.fell()
    vx, vy = log.final_velocity(2.0)
    assert abs(vx - 0.6) <= 0.09 and abs(vy - 0.2) <= 0.05, (vx, vy)
    p = log.placement_error_rms()
    assert p["step_length"] <= 0.01 and p["step_width"] <= 0.01, p
    for stance in ("left", "right"):
        t = [s["t_ssp"] for s in log.steps if s["t"] > 5.5 and s["stance"] == stance]
        assert abs(float(np.mean(t)) - 0.35) <= 0.015, (stance, t)
