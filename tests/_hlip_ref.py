"""Independent reference for the H-LIP tests: numerical integration of the hybrid dynamics.

Nothing here uses hlip's closed forms: the SSP (``xddot = lam^2 x``) and the DSP (``xddot = 0``) are
integrated with scipy's ``solve_ivp`` (DOP853, tight tolerances) and periodic orbits are found by
solving the periodicity conditions numerically. The conditions are affine in the unknowns (the flows
are linear), so they are solved exactly by probing the residual at the origin and along each unit
vector and solving the resulting linear system; ``scipy.optimize.fsolve`` then polishes the root.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

RTOL = 1e-12
ATOL = 1e-14


def lam_of(z0: float, g: float) -> float:
    return math.sqrt(g / z0)


def ssp_ivp(lam: float, x0: float, v0: float, t: float) -> tuple[float, float]:
    """Integrate the SSP ``xddot = lam^2 x`` for ``t`` seconds."""
    if t == 0.0:
        return x0, v0
    sol = solve_ivp(
        lambda _t, y: [y[1], lam * lam * y[0]], (0.0, t), [x0, v0], method="DOP853", rtol=RTOL, atol=ATOL
    )
    return float(sol.y[0, -1]), float(sol.y[1, -1])


def dsp_ivp(x0: float, v0: float, t: float) -> tuple[float, float]:
    """Integrate the DSP ``xddot = 0`` for ``t`` seconds."""
    if t == 0.0:
        return x0, v0
    sol = solve_ivp(lambda _t, y: [y[1], 0.0], (0.0, t), [x0, v0], method="DOP853", rtol=RTOL, atol=ATOL)
    return float(sol.y[0, -1]), float(sol.y[1, -1])


def step_ivp(lam: float, t_ssp: float, t_dsp: float, x: float, v: float, step: float) -> tuple[float, float]:
    """Pre-impact state -> DSP -> support switch ``x - l`` -> SSP -> next pre-impact state."""
    xd, vd = dsp_ivp(x, v, t_dsp)
    return ssp_ivp(lam, xd - step, vd, t_ssp)


def solve_conditions(res: Callable[[np.ndarray], list[float]], n: int) -> np.ndarray:
    """Root of the affine residual ``res`` in R^n (linear solve, then an fsolve polish)."""
    r0 = np.asarray(res(np.zeros(n)), float)
    J = np.column_stack([np.asarray(res(np.eye(n)[i]), float) - r0 for i in range(n)])
    z = np.linalg.solve(J, -r0)
    try:
        z_polished, _info, ier, _msg = fsolve(res, z, full_output=True, xtol=1e-12)
    except ValueError:  # e.g. subnormal inputs: the finite differences of fsolve overflow to inf/nan
        return z
    return np.asarray(z_polished if ier == 1 and np.all(np.isfinite(z_polished)) else z, float)


def p1_reference(lam: float, t_ssp: float, t_dsp: float, vd: float) -> dict[str, float]:
    """The P1 orbit of average velocity ``vd``: solve ``F(x, v, l) = (x, v)`` with ``l = vd T``."""
    step = vd * (t_ssp + t_dsp)

    def res(z: np.ndarray) -> list[float]:
        xn, vn = step_ivp(lam, t_ssp, t_dsp, z[0], z[1], step)
        return [xn - z[0], vn - z[1]]

    x, v = solve_conditions(res, 2)
    return {
        "x_pre": float(x),
        "v_pre": float(v),
        "x_post": float(x + t_dsp * v - step),
        "v_post": float(v),
        "l": step,
    }


def p2_reference(lam: float, t_ssp: float, t_dsp: float, vd: float, x_left: float) -> dict[str, float]:
    """The P2 orbit of average velocity ``vd`` with left pre-impact position ``x_left``.

    Unknowns v_L, x_R, v_R, l_L, l_R; equations: left step maps L to R, right step maps R back to L,
    and the two steps cover ``2 vd T``.
    """
    T = t_ssp + t_dsp

    def res(z: np.ndarray) -> list[float]:
        vl, xr, vr, ll, lr = z
        x1, v1 = step_ivp(lam, t_ssp, t_dsp, x_left, vl, ll)
        x2, v2 = step_ivp(lam, t_ssp, t_dsp, xr, vr, lr)
        return [x1 - xr, v1 - vr, x2 - x_left, v2 - vl, ll + lr - 2.0 * vd * T]

    vl, xr, vr, ll, lr = solve_conditions(res, 5)
    return {
        "xl": x_left,
        "vl": float(vl),
        "xr": float(xr),
        "vr": float(vr),
        "ll": float(ll),
        "lr": float(lr),
        "xl_post": float(xr + t_dsp * vr - lr),
        "xr_post": float(x_left + t_dsp * vl - ll),
    }
