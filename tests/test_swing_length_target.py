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
