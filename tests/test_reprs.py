"""Readable reprs of controllers and results, and the distinct names of the two deadbeat gains."""

from __future__ import annotations

import numpy as np
import pytest

import hlip
from hlip import HLIPParams, LinearStepping, P1Stepping, P2Stepping, p1_orbit, rollout, simulate


def test_controller_reprs_name_the_orbit_velocity_and_gain() -> None:
    p = HLIPParams()
    r1 = repr(P1Stepping(p, 0.5))
    assert r1.startswith("P1Stepping(P1, velocity=0.5 m/s")
    assert f"gain={p.deadbeat_gain:.6g} s" in r1
    r2 = repr(P2Stepping(p, 0.3, 0.05, 0.2))
    assert "P2, velocity=0.3 m/s, x_minus_left=0.05 m, gain=0.2 s" in r2
    k1, k2 = hlip.deadbeat_gain_vector(p)
    r3 = repr(LinearStepping(p1_orbit(p, 0.2)))
    assert f"gain_vector=[{k1:.6g}, {k2:.6g} s]" in r3
    assert "object at 0x" not in r1 + r2 + r3


def test_result_reprs_summarise_instead_of_dumping_arrays() -> None:
    p = HLIPParams()
    ctrl = P1Stepping(p, 0.5)
    roll = rollout(p, 0.1, 0.2, ctrl, 3)
    assert repr(roll).startswith("StepRollout(3 steps, final pre-impact x = ")
    traj = simulate(p, 0.0, 0.3, ctrl, 4)
    text = repr(traj)
    assert text.startswith(f"HLIPTrajectory({traj.t.size} samples") and "4 steps" in text
    assert len(text) < 120


def test_vector_and_scalar_deadbeat_gains_have_distinct_names() -> None:
    p = HLIPParams()
    vec = hlip.deadbeat_gain_vector(p)
    assert vec.shape == (2,)
    assert isinstance(p.deadbeat_gain, float)
    with pytest.warns(DeprecationWarning, match="deadbeat_gain_vector"):
        old = hlip.deadbeat_gain(p)
    np.testing.assert_array_equal(old, vec)
