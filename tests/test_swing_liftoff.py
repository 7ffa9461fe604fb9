"""The swing height's smooth lift-off (``GaitParams.swing_liftoff="smooth"``, docs/cassie.md (g)):
zero upward acceleration at lift-off, C2 at the apex, the same apex and the same falling half as
the default ``sin^2`` bump, and the bump's derivatives the derivatives of its value."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from hlip.planner import GaitParams
from hlip.planner.trajectories import swing_bump, swing_height_target

T = GaitParams().t_ssp_s


def test_smooth_liftoff_starts_without_acceleration_and_sin2_does_not():
    assert swing_bump(0.0, T, True) == (0.0, 0.0, 0.0)
    b, db, ddb = swing_bump(0.0, T, False)
    assert (b, db) == (0.0, 0.0)
    assert ddb == pytest.approx(2 * (math.pi / T) ** 2, rel=1e-12)
    # the acceleration ramps up over the first ~0.04 s (a quintic: linear in t at lift-off)
    assert swing_bump(0.005, T, True)[2] < 0.25 * ddb
    assert max(swing_bump(t, T, True)[2] for t in np.linspace(0, 0.5 * T, 200)) <= 1.01 * ddb


def test_smooth_liftoff_is_c2_at_the_apex_and_equal_on_the_falling_half():
    eps = 1e-9
    before = np.array(swing_bump(0.5 * T - eps, T, True))
    after = np.array(swing_bump(0.5 * T + eps, T, True))
    np.testing.assert_allclose(before, after, atol=1e-6)
    np.testing.assert_allclose(before, [1.0, 0.0, -2 * (math.pi / T) ** 2], atol=1e-6)
    for t in np.linspace(0.5 * T, T, 11):
        assert swing_bump(t, T, True) == swing_bump(t, T, False)
    # the bump stays within [0, 1] and rises monotonically on the first half
    vals = [swing_bump(t, T, True)[0] for t in np.linspace(0, 0.5 * T, 101)]
    assert min(vals) >= 0.0 and max(vals) <= 1.0 + 1e-12
    assert all(b >= a for a, b in itertools.pairwise(vals))


@pytest.mark.parametrize("smooth", [False, True])
def test_bump_derivatives_are_the_derivatives_of_its_value(smooth):
    h = 1e-6
    for t in np.linspace(0.01, T - 0.01, 23):
        b0, db, ddb = swing_bump(t, T, smooth)
        bp, bm = swing_bump(t + h, T, smooth)[0], swing_bump(t - h, T, smooth)[0]
        assert db == pytest.approx((bp - bm) / (2 * h), rel=1e-5, abs=1e-6)
        assert ddb == pytest.approx((bp - 2 * b0 + bm) / h**2, rel=1e-3, abs=2e-3)


def test_height_target_uses_the_smooth_bump_only_on_the_rising_half():
    gp = GaitParams()
    gs = dataclasses.replace(gp, swing_liftoff="smooth")
    assert swing_height_target(gs, 0.0, 0.01)[2] == pytest.approx(0.0, abs=1e-12)
    assert swing_height_target(gp, 0.0, 0.01)[2] > 15.0  # m/s^2
    for t in np.linspace(0.5 * T, 1.2 * T, 9):
        assert swing_height_target(gs, t, 0.01) == swing_height_target(gp, t, 0.01)
