"""The closed chain's kernels rewritten for speed (hlip.robots.cassie.chain_kernels) against the forms
they replaced, at 0 ulp: the Newton step into a workspace, the impedance with its constant powers
computed once."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip.robots.cassie import chain_kernels as ck
from hlip.robots.cassie.closed_chain import ClosedChainSolver
from hlip.robots.cassie.model import load_model

FloatArray = NDArray[np.float64]


@njit(cache=True)
def _old_step(op: FloatArray, res: FloatArray) -> FloatArray:
    """The step as ``newton_step`` computed it before ``newton_step_into`` (an allocating product)."""
    return -(op @ res)


@njit(cache=True)
def _old_impedance(r: float, solimp: FloatArray) -> float:
    """``_impedance`` as it was: both powers evaluated at every call."""
    d0, dw, width, mid, power = solimp[0], solimp[1], solimp[2], solimp[3], solimp[4]
    x = abs(r) / width
    if x >= 1.0 or width <= 0.0:
        return dw
    if x <= mid:
        y = x**power / mid ** (power - 1.0)
    else:
        y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1.0)
    return d0 + y * (dw - d0)


@njit(cache=True)
def _new_impedance(r: float, solimp: FloatArray) -> float:
    lo, hi = ck._denominators(solimp)
    return ck._impedance(r, solimp, lo, hi)


def test_newton_step_into_same_bits() -> None:
    """``newton_step_into`` moves ``qpos`` exactly as the old step ``-(op @ res)`` applied by the same
    update (hinges added, balls by the quaternion exponential), on the chain's own unknowns."""
    cc = ClosedChainSolver(load_model(), compliant=True)
    rng = np.random.default_rng(3)
    n_x, m = cc.n_x, cc._res.shape[0]
    dx = np.zeros(n_x)
    for _ in range(50):
        op = rng.normal(0.0, 1.0, (n_x, m))
        res = rng.normal(0.0, 1e-3, m)
        q0 = cc.d.qpos.copy()
        a, b = q0.copy(), q0.copy()
        ck.newton_step_into(op, res, a, cc.x_qadr, cc.x_ball, dx)
        np.testing.assert_array_equal(dx, _old_step(op, res))
        ck.newton_step(op, res, b, cc.x_qadr, cc.x_ball)
        np.testing.assert_array_equal(a, b)
        assert np.abs(a - q0).max() > 1e-6  # the step moved the joints


def test_impedance_hoisted_powers_same_bits() -> None:
    """The impedance with ``mid ** (power - 1)``, ``(1 - mid) ** (power - 1)`` passed in equals the
    old one at 0 ulp over both branches and beyond the width, for the model's solimp and others."""
    cc = ClosedChainSolver(load_model(), compliant=True)
    cases = [cc.ach_solimp, np.array([0.9, 0.95, 0.001, 0.5, 2.0]), np.array([0.5, 0.99, 0.01, 0.3, 3.7])]
    for solimp in cases:
        width = float(solimp[2])
        for r in np.concatenate([np.linspace(-1.5 * width, 1.5 * width, 2001), [0.0, width, 1e-13]]):
            assert _new_impedance(float(r), solimp) == _old_impedance(float(r), solimp)
