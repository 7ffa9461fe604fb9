"""Compiled (numba) fast path of the H-LIP step law, :meth:`StepPlanner.desired_steps`.

Per evaluation the planner predicts the pre-impact state of both planes along the LIP flow (seed
Eq. 3) to its horizon and applies the P1 / P2 laws (seed Eqs. 13 and 19, Theorems 2.1-2.2) plus
the model-error correction, the virtual-point offsets and the leg-crossing clamp. In Python that is
~10 us of small-array and attribute overhead for ~30 floating-point operations; :func:`step_law`
does the same operations in the same order on floats (so the result is the reference's bit for
bit: tests/test_step_law_kernel.py) from a table of the planner's per-stance constants
(``StepPlanner.law_table``, rebuilt by the planner whenever they change: the velocity, a touchdown, a
reset of the estimate).

Table layout (float64, ``N_PAR`` entries): ``[0]`` lambda [1/s], ``[1]`` T_DSP [s], ``[2]`` the
leg-crossing limit [m], ``[3]`` 1 when the coronal prediction is about the real foot; per plane p
(0 sagittal, 1 coronal) at ``4 + 5 p``: the law's kind (1 P1, 2 P2), sigma [1/s] (sigma1 or
sigma2), the orbit offset d2 [m/s] (P2; 0 unused for P1), the gain K [s], unused; per stance s
(0 left, 1 right) at ``14 + 9 s``: the horizons of both planes [s], the orbit's pre-impact
velocities v* of both planes [m/s], the correction (x, y) [m], the virtual-point offsets of s and
of the other stance [m], the coronal-state offset [m] (:meth:`StepPlanner.coronal_state`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["N_PAR", "cached_on_disk", "step_law"]

N_PAR = 32


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds :func:`step_law` for this source, numba and CPU."""
    return numba_cache.cached_on_disk((step_law,))


@njit(cache=True)
def _law(par: NDArray[np.float64], base: int, x: float, v: float, v_pre: float) -> float:
    """The plane's law at ``par[base:]`` on the pre-impact state (x [m], v [m/s]): P1
    ``x + T_DSP v + v / sigma1 + K (v - v*)`` (seed Eq. 13), P2
    ``x + T_DSP v + (v - d2) / sigma2 - K (v - v*_s)`` (seed Eq. 19), in numpy's order."""
    t_dsp = par[1]
    if par[base] == 1.0:
        l1 = x + t_dsp * v + v / par[base + 1]
        return l1 + par[base + 3] * (v - v_pre)
    l2 = x + t_dsp * v + (v - par[base + 2]) / par[base + 1]
    return l2 - par[base + 3] * (v - v_pre)


@njit(cache=True)
def step_law(
    par: NDArray[np.float64],
    x: float,
    vx: float,
    y: float,
    vy: float,
    t_in_ssp_s: float,
    side: int,
    out: NDArray[np.float64],
) -> None:
    """Desired (step length, step width) [m] into ``out[0:2]``: :meth:`StepPlanner.desired_steps`
    for the COM state (x, vx, y, vy) about the stance foot at ``t_in_ssp_s`` [s] of the SSP of
    ``side`` (0 left, 1 right), with ``par`` the planner's ``law_table``."""
    lam = par[0]
    s = 14 + 9 * side
    # sagittal: predict to the horizon (seed Eq. 3), then the law
    tau = par[s] - t_in_ssp_s
    if tau < 0.0:
        tau = 0.0
    c, sh = math.cosh(lam * tau), math.sinh(lam * tau)
    xp, vxp = c * x + sh / lam * vx, lam * sh * x + c * vx
    lx = _law(par, 4, xp, vxp, par[s + 2])
    # coronal: about the real foot, then the virtual point; or about the (virtual) point throughout
    tau = par[s + 1] - t_in_ssp_s
    if tau < 0.0:
        tau = 0.0
    c, sh = math.cosh(lam * tau), math.sinh(lam * tau)
    cso = par[s + 8]
    if par[3] == 1.0:
        yp, vp = c * y + sh / lam * vy, lam * sh * y + c * vy
        ly = _law(par, 9, yp - cso, vp, par[s + 3])
    else:
        yc = y - cso
        ly = _law(par, 9, c * yc + sh / lam * vy, lam * sh * yc + c * vy, par[s + 3])
    lx += par[s + 4]
    ly += par[s + 5]
    ly = ly + par[s + 6] - par[s + 7]
    w = par[2]
    if side == 0:
        if -w < ly:
            ly = -w
    elif w > ly:
        ly = w
    out[0] = lx
    out[1] = ly
