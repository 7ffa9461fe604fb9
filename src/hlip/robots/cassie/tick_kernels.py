"""The controller's tick after the kinematics as one compiled call per domain (issue 12, sixth round).

:meth:`hlip.robots.cassie.controller.CassieController.step` (its fused path, the default) makes, per
tick, the compiled kinematics update, the domain machine and the planner's events in Python, then one
of these kernels: the output rows (:func:`~hlip.robots.cassie.kernels.ssp_outputs` /
:func:`~hlip.robots.cassie.kernels.dsp_outputs`), their targets and errors
(:func:`~hlip.robots.cassie.kernels.ssp_targets` / :func:`~hlip.robots.cassie.kernels.dsp_targets`),
the stance contact rows, the loop-closure rows and the whole QP (the stacked right-hand sides solved
with MuJoCo's sparse factor of M, the Schur complement and assembly, the CLF row's bound and the
dual active set: :func:`hlip.wbc.solvers.dual_active_set.build_solve`). These are the kernels the
reference path (``CassieController(..., fused=False)``) calls one by one from Python, called here
in the same order on the same arrays, so the torques are the reference's bit for bit
(tests/test_tick_fused.py).

The arguments are the controller's own arrays (float64, C-contiguous, allocated once; the QP's from
:func:`hlip.wbc.qp.prepare_compiled_build`, per domain and stance): nothing is allocated per tick
but the answer ``z`` (the work arrays of the build and the active set are the table's ``work``).
They are passed as one table of addresses and shapes
(:func:`hlip.robots.cassie.kernels.array_table`, built once per argument set; the kernels view
each entry with ``numba.carray``) instead of ~50 array arguments: numba's type check and unboxing of an array
argument costs ~0.05 us, ~2.5 us of a 70-argument call. The table is raw addresses, valid while
the arrays live: the controller keeps them with it and checks their dtype and layout when it
builds the table.
"""

from __future__ import annotations

from numba import njit

from hlip import numba_cache
from hlip.robots.cassie.kernels import (
    array_table,
    contact_rows,
    dsp_outputs,
    dsp_targets,
    loop_rows,
    ssp_outputs,
    ssp_targets,
    view1,
    view2,
    view3,
)
from hlip.wbc.solvers.dual_active_set import build_solve

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "DSP_INT_ARGS",
    "DSP_SLOTS",
    "SSP_INT_ARGS",
    "SSP_SLOTS",
    "array_table",  # (re-exported from kernels: the controller builds its tables with it)
    "cached_on_disk",
    "dsp_tick",
    "ssp_tick",
]

# the arrays of the kernels' tables, in table order (named as the kernels they go to name them)
_ROWS_QP = (
    "Jc", "jdqd_c", "bases", "J_loop", "jdqd_loop", "Y", "X", "h", "Jh", "jdqd_h", "lam", "eps",
    "w_out", "diag", "F", "H", "g", "A", "b", "C", "l0", "u", "lo", "lb", "ub", "work", "qLD",
    "dinv",
)  # fmt: skip
SSP_SLOTS = (
    "P", "J", "jdqd", "R", "qvel", "y", "jac", "jdqd_y", "par", "plan", "rate", "step0", "V",
    "yd", "ydd", "yddd", "e", "edot", "ld", "p_ankle", "p_com", *_ROWS_QP,
)  # fmt: skip
DSP_SLOTS = (
    "P", "J", "jdqd", "R", "qvel", "pelvis_xy", "y", "jac", "jdqd_y", "p_com", "trail", "lead",
    "yd", "ydd", "yddd", "e", "edot", "V", "p_ankle", *_ROWS_QP,
)  # fmt: skip
# the positions of :func:`ssp_tick`'s / :func:`dsp_tick`'s integer arguments (stance, nu, max_iter;
# i_trail, nu, max_iter): a compiled entry whose signature has an integer anywhere else (a float
# argument given as an int on the first call) would truncate later floats, and is not taken
# (hlip.numba_entry.compiled_entry)
SSP_INT_ARGS = (2, 14, 22)
DSP_INT_ARGS = (13, 16, 24)


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds both tick kernels (:func:`hlip.numba_cache.cached_on_disk`)."""
    return numba_cache.cached_on_disk((ssp_tick, dsp_tick))


@njit(cache=True, error_model="numpy")
def _solve(
    t, o, structure, nu, jac, jdqd_y, yddd, e, edot, slack_linear, P11, P12, P22, c3, pd_reference,
    tol, max_iter, eliminate,
):  # fmt: skip  # pragma: no cover (compiled)
    """build_solve on the table's QP entries from ``o`` (the order of ``_ROWS_QP``)."""
    Jc, jdqd_c = view2(t, o), view1(t, o + 1)
    Y, XT, h, Jh, jdqd_h = view2(t, o + 5), view2(t, o + 6), view1(t, o + 7), view2(t, o + 8), view1(t, o + 9)
    lam, eps, w_out, diag = view2(t, o + 10), view1(t, o + 11), view1(t, o + 12), view1(t, o + 13)
    F, H, g, A, b = view2(t, o + 14), view2(t, o + 15), view1(t, o + 16), view2(t, o + 17), view1(t, o + 18)
    C, l0, u = view2(t, o + 19), view1(t, o + 20), view1(t, o + 21)
    lo, lb, ub, work = view1(t, o + 22), view1(t, o + 23), view1(t, o + 24), view1(t, o + 25)
    return build_solve(
        view1(t, o + 26), view1(t, o + 27), structure, Y, XT, nu, Jc, h, Jh, jdqd_h, lam, jac,
        jdqd_y, yddd, Jc, jdqd_c, e, edot, eps, w_out, diag, slack_linear, P11, P12, P22, c3, F,
        pd_reference, H, g, A, b, C, l0, u, lo, lb, ub, work, tol, max_iter, eliminate,
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def ssp_tick(
    t, feet, stance, ts, swing_start_m, swing_z0_m, profile, Lp, Lpd, Lpdd, plan_ts, level, lam2,
    structure, nu, slack_linear, P11, P12, P22, c3, pd_reference, tol, max_iter, eliminate,
):  # fmt: skip  # pragma: no cover (compiled)
    """One SSP tick after the kinematics, its arrays from the table ``t`` (:data:`SSP_SLOTS` order,
    :func:`array_table`): :func:`~hlip.robots.cassie.kernels.ssp_outputs` into (``y``, ``jac``,
    ``jdqd_y``), :func:`~hlip.robots.cassie.kernels.ssp_targets` (its scalars the arguments here),
    the contact rows of the stance foot ``feet`` into (``Jc``, ``jdqd_c``), the loop rows into
    (``J_loop``, ``jdqd_loop``: the first rows of ``Jh``, ``jdqd_h``) and
    :func:`~hlip.wbc.solvers.dual_active_set.build_solve` (from ``structure``, the sparsity of M's
    factor, on; the factor ``qLD`` / ``dinv`` in the table). Returns
    build_solve's (u_clf, V, z, status, iterations, finite)."""
    P, J, jdqd, R, qvel = view2(t, 0), view3(t, 1), view2(t, 2), view2(t, 3), view1(t, 4)
    y, jac, jdqd_y = view1(t, 5), view2(t, 6), view1(t, 7)
    yd, ydd, yddd, e, edot = view1(t, 13), view1(t, 14), view1(t, 15), view1(t, 16), view1(t, 17)
    ssp_outputs(P, J, jdqd, R, qvel, stance, y, jac, jdqd_y)
    ssp_targets(
        view1(t, 8), ts, swing_start_m, swing_z0_m, profile, Lp, Lpd, Lpdd, view1(t, 9), view1(t, 10),
        plan_ts, view1(t, 11), P, view2(t, 12), stance, y, jac, qvel, yd, ydd, yddd, e, edot,
        view1(t, 18), level, view2(t, 19), view1(t, 20), lam2,
    )  # fmt: skip
    o = 21
    contact_rows(P, J, jdqd, feet, view2(t, o), view1(t, o + 1))
    loop_rows(J, jdqd, view3(t, o + 2), view2(t, o + 3), view1(t, o + 4))
    return _solve(
        t, o, structure, nu, jac, jdqd_y, yddd, e, edot, slack_linear, P11, P12, P22, c3, pd_reference,
        tol, max_iter, eliminate,
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def dsp_tick(
    t, feet, standing, time_s, blend_s, L0, L_left0, L_right0, sway_on, a2, a3, tau, profile, i_trail,
    level, structure, nu, slack_linear, P11, P12, P22, c3, pd_reference, tol, max_iter, eliminate,
):  # fmt: skip  # pragma: no cover (compiled)
    """One standing or walking-DSP tick after the kinematics, as :func:`ssp_tick` (the table in
    :data:`DSP_SLOTS` order): :func:`~hlip.robots.cassie.kernels.dsp_outputs` (the standing set of
    7 rows, as the controller's DSP targets use), :func:`~hlip.robots.cassie.kernels.dsp_targets`
    (``time_s``: its ``t``), the contact rows of both feet, the loop rows and build_solve."""
    P, J, jdqd, R, qvel = view2(t, 0), view3(t, 1), view2(t, 2), view2(t, 3), view1(t, 4)
    y, jac, jdqd_y = view1(t, 6), view2(t, 7), view1(t, 8)
    yd, ydd, yddd, e, edot = view1(t, 12), view1(t, 13), view1(t, 14), view1(t, 15), view1(t, 16)
    dsp_outputs(P, J, jdqd, R, qvel, view1(t, 5), True, y, jac, jdqd_y)
    dsp_targets(
        standing, time_s, blend_s, L0, L_left0, L_right0, view1(t, 9), sway_on, a2, a3, tau, profile,
        i_trail, view1(t, 10), view1(t, 11), y, jac, qvel, yd, ydd, yddd, e, edot, level, P, view2(t, 17),
        view2(t, 18),
    )  # fmt: skip
    o = 19
    contact_rows(P, J, jdqd, feet, view2(t, o), view1(t, o + 1))
    loop_rows(J, jdqd, view3(t, o + 2), view2(t, o + 3), view1(t, o + 4))
    return _solve(
        t, o, structure, nu, jac, jdqd_y, yddd, e, edot, slack_linear, P11, P12, P22, c3, pd_reference,
        tol, max_iter, eliminate,
    )  # fmt: skip
