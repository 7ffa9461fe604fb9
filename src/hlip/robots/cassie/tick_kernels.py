"""The controller's tick after the kinematics as one compiled call per domain (issue 12, sixth round).

:meth:`hlip.robots.cassie.controller.CassieController.step` (its fused path, the default) makes, per
tick, the compiled kinematics update, the domain machine and the planner's events in Python, then one
of these kernels: the output rows (:func:`~hlip.robots.cassie.kernels.ssp_outputs` /
:func:`~hlip.robots.cassie.kernels.dsp_outputs`), their targets and errors
(:func:`~hlip.robots.cassie.kernels.ssp_targets` / :func:`~hlip.robots.cassie.kernels.dsp_targets`),
the stance contact rows, the loop-closure rows and the whole QP (the stacked rows, ``mj_solveM`` by
address, the Schur complement and assembly, the CLF row's bound and the dual active set:
:func:`hlip.wbc.solvers.dual_active_set.build_solve`). These are the kernels the reference path
(``CassieController(..., fused=False)``) calls one by one from Python, called here in the same order
on the same arrays, so the torques are the reference's bit for bit (tests/test_tick_fused.py).

The arguments are the controller's own arrays (float64, C-contiguous, allocated once; the QP's from
:func:`hlip.wbc.qp._prepare`, cached per domain and stance): nothing is allocated per tick but the
active set's work arrays and its answer ``z``.
"""

from __future__ import annotations

from numba import njit

from hlip import numba_cache
from hlip.robots.cassie.kernels import (
    contact_rows,
    dsp_outputs,
    dsp_targets,
    loop_rows,
    ssp_outputs,
    ssp_targets,
)
from hlip.wbc.solvers.dual_active_set import build_solve

__all__ = ["cached_on_disk", "dsp_tick", "ssp_tick"]


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds both tick kernels (:func:`hlip.numba_cache.cached_on_disk`)."""
    return numba_cache.cached_on_disk((ssp_tick, dsp_tick))


@njit(cache=True)
def ssp_tick(
    P, J, jdqd, R, qvel, stance, y, jac, jdqd_y,
    par, ts, swing_start_m, swing_z0_m, profile, Lp, Lpd, Lpdd, plan, rate, plan_ts, step0, V,
    yd, ydd, yddd, e, edot, ld, level, p_ankle, p_com, lam2,
    feet, Jc, jdqd_c, bases, J_loop, jdqd_loop,
    fn, m, d, Y, X, nu, h, Jh, jdqd_h, qdd, lam, eps, w_out, diag, slack_linear, P11, P12, P22, c3,
    F, pd_reference, H, g, A, b, C, q0, l0, u, lo, lb, ub, tol, max_iter,
):  # fmt: skip  # pragma: no cover (compiled)
    """One SSP tick after the kinematics: :func:`~hlip.robots.cassie.kernels.ssp_outputs` into
    (``y``, ``jac``, ``jdqd_y``), :func:`~hlip.robots.cassie.kernels.ssp_targets` (its arguments
    from ``par`` to ``lam2``, the points' ``P``, ``V`` and ``qvel`` shared), the contact rows of the
    stance foot ``feet`` into (``Jc``, ``jdqd_c``), the loop rows into (``J_loop``, ``jdqd_loop``:
    the first rows of ``Jh``, ``jdqd_h``) and :func:`~hlip.wbc.solvers.dual_active_set.build_solve`
    (from ``fn`` on: its arguments, the rows above in their places). Returns build_solve's (u_clf,
    V, z, status, iterations, finite)."""
    ssp_outputs(P, J, jdqd, R, qvel, stance, y, jac, jdqd_y)
    ssp_targets(
        par, ts, swing_start_m, swing_z0_m, profile, Lp, Lpd, Lpdd, plan, rate, plan_ts, step0,
        P, V, stance, y, jac, qvel, yd, ydd, yddd, e, edot, ld, level, p_ankle, p_com, lam2,
    )  # fmt: skip
    contact_rows(P, J, jdqd, feet, Jc, jdqd_c)
    loop_rows(J, jdqd, bases, J_loop, jdqd_loop)
    return build_solve(
        fn, m, d, Y, X, nu, Jc, h, Jh, jdqd_h, qdd, lam, jac, jdqd_y, yddd, Jc, jdqd_c, e, edot, eps,
        w_out, diag, slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, A, b, C, q0, l0, u, lo,
        lb, ub, tol, max_iter,
    )  # fmt: skip


@njit(cache=True)
def dsp_tick(
    P, J, jdqd, R, qvel, pelvis_xy, y, jac, jdqd_y,
    standing, t, blend_s, L0, L_left0, L_right0, p_com, sway_on, a2, a3, tau, profile, i_trail,
    trail, lead, yd, ydd, yddd, e, edot, level, V, p_ankle,
    feet, Jc, jdqd_c, bases, J_loop, jdqd_loop,
    fn, m, d, Y, X, nu, h, Jh, jdqd_h, qdd, lam, eps, w_out, diag, slack_linear, P11, P12, P22, c3,
    F, pd_reference, H, g, A, b, C, q0, l0, u, lo, lb, ub, tol, max_iter,
):  # fmt: skip  # pragma: no cover (compiled)
    """One standing or walking-DSP tick after the kinematics: :func:`~hlip.robots.cassie.kernels.
    dsp_outputs` (the standing set of 7 rows, as the controller's DSP targets use), :func:`~hlip.
    robots.cassie.kernels.dsp_targets`, the contact rows of both feet, the loop rows and
    :func:`~hlip.wbc.solvers.dual_active_set.build_solve`, as :func:`ssp_tick`."""
    dsp_outputs(P, J, jdqd, R, qvel, pelvis_xy, True, y, jac, jdqd_y)
    dsp_targets(
        standing, t, blend_s, L0, L_left0, L_right0, p_com, sway_on, a2, a3, tau, profile, i_trail,
        trail, lead, y, jac, qvel, yd, ydd, yddd, e, edot, level, P, V, p_ankle,
    )  # fmt: skip
    contact_rows(P, J, jdqd, feet, Jc, jdqd_c)
    loop_rows(J, jdqd, bases, J_loop, jdqd_loop)
    return build_solve(
        fn, m, d, Y, X, nu, Jc, h, Jh, jdqd_h, qdd, lam, jac, jdqd_y, yddd, Jc, jdqd_c, e, edot, eps,
        w_out, diag, slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, A, b, C, q0, l0, u, lo,
        lb, ub, tol, max_iter,
    )  # fmt: skip
