"""Compiled (numba) arithmetic of the closed-chain solver (:mod:`hlip.robots.cassie.closed_chain`).

After ``mj_kinematics`` has placed the bodies, :func:`chain_terms` evaluates the loop-closure residuals
and the translational Jacobians of the loop anchors and the foot points, column by column from the
joint axes (a hinge column is ``a x (p - anchor)`` with the world axis ``a = xaxis``; a ball joint's
three columns use the child body's frame axes, MuJoCo's convention for ball velocities), only for
the leg DOFs and only where the joint is an ancestor of the point's body. tests/test_cassie_closed_chain.py
checks them against ``mj_jac``. ``cache=True``: compiled once per machine.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.wbc.kernels import cholesky_solve

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "chain_outputs",
    "chain_outputs_into",
    "chain_terms",
    "compliant_loops",
    "dls_operator",
    "dls_operator_into",
    "foot_covariances",
    "newton_step",
    "newton_step_into",
    "predict_residual",
]

FloatArray = NDArray[np.float64]


@njit(cache=True)
def chain_terms(
    xpos: FloatArray,
    xmat: FloatArray,
    xanchor: FloatArray,
    xaxis: FloatArray,
    pt_body: NDArray[np.int64],
    pt_local: FloatArray,
    col_kind: NDArray[np.int64],
    col_jnt: NDArray[np.int64],
    col_body: NDArray[np.int64],
    col_axis: NDArray[np.int64],
    anc: NDArray[np.bool_],
    n_loop: int,
    pts: FloatArray,
    jac: FloatArray,
    res: FloatArray,
    jac_loop: FloatArray,
) -> float:
    """Points ``pts`` (n_pt, 3) [m], their Jacobians ``jac`` (n_pt, 3, n_col) over the columns, and
    for the first ``2 n_loop`` points (anchor pairs) the residuals ``res`` (3 n_loop,) [m] and rows
    ``jac_loop`` (3 n_loop, n_col). Returns ``max |res|`` [m]."""
    n_pt = pt_body.shape[0]
    n_col = col_kind.shape[0]
    for i in range(n_pt):
        b = pt_body[i]
        for r in range(3):
            s = xpos[b, r]
            for c in range(3):
                s += xmat[b, 3 * r + c] * pt_local[i, c]
            pts[i, r] = s
        for k in range(n_col):
            if not anc[b, k]:
                jac[i, 0, k] = 0.0
                jac[i, 1, k] = 0.0
                jac[i, 2, k] = 0.0
                continue
            j = col_jnt[k]
            if col_kind[k] == 0:
                a0, a1, a2 = xaxis[j, 0], xaxis[j, 1], xaxis[j, 2]
            else:
                bb, ax = col_body[k], col_axis[k]
                a0, a1, a2 = xmat[bb, ax], xmat[bb, 3 + ax], xmat[bb, 6 + ax]
            d0 = pts[i, 0] - xanchor[j, 0]
            d1 = pts[i, 1] - xanchor[j, 1]
            d2 = pts[i, 2] - xanchor[j, 2]
            jac[i, 0, k] = a1 * d2 - a2 * d1
            jac[i, 1, k] = a2 * d0 - a0 * d2
            jac[i, 2, k] = a0 * d1 - a1 * d0
    worst = 0.0
    for e in range(n_loop):
        for r in range(3):
            v = pts[2 * e, r] - pts[2 * e + 1, r]
            res[3 * e + r] = v
            worst = max(worst, abs(v))
            for k in range(n_col):
                jac_loop[3 * e + r, k] = jac[2 * e, r, k] - jac[2 * e + 1, r, k]
    return worst


@njit(cache=True)
def dls_operator(jac_loop: FloatArray, n_x: int, damping: float) -> FloatArray:
    """``(Jx^T Jx + mu I)^-1 Jx^T`` for the first ``n_x`` columns ``Jx`` of ``jac_loop`` (Cholesky)."""
    out = np.empty((n_x, jac_loop.shape[0]))
    dls_operator_into(jac_loop, n_x, damping, np.empty((n_x, n_x)), np.empty(n_x), out)
    return out


@njit(cache=True)
def dls_operator_into(
    jac_loop: FloatArray, n_x: int, damping: float, a: FloatArray, y: FloatArray, out: FloatArray
) -> None:
    """:func:`dls_operator` into ``out`` (n_x, rows) with the workspace ``a`` (n_x, n_x): no
    allocation (the estimator's fused tick). ``y`` (n_x,) is not used (the substitutions run in
    ``out``; the fused estimator tick's table keeps its slot, which holds that tick's Newton steps)."""
    m = jac_loop.shape[0]
    # a = Jx^T Jx + mu I (lower triangle), each entry summed over the rows in order; the loops run
    # row by row (the same sums as entry by entry, so the same bits) for the pipelines' sake
    for i in range(n_x):
        for j in range(i + 1):
            a[i, j] = 0.0
    for r in range(m):
        for i in range(n_x):
            ji = jac_loop[r, i]
            for j in range(i + 1):
                a[i, j] += ji * jac_loop[r, j]
    for i in range(n_x):
        a[i, i] += damping
    # a = L L^T in place (lower triangle; the upper one is never read), then L L^T X = Jx^T for all
    # m columns at once, in ``out`` (the Schur system's factor and substitutions, one arithmetic)
    for i in range(n_x):
        for c in range(m):
            out[i, c] = jac_loop[c, i]
    cholesky_solve(a, out, n_x, m)


@njit(cache=True)
def chain_outputs(
    op: FloatArray,
    jac_loop: FloatArray,
    jac: FloatArray,
    n_x: int,
    qd_meas: FloatArray,
    foot_pts: NDArray[np.int64],
    n_meas_leg: int,
    heel_x: NDArray[np.int64],
    qd_x: FloatArray,
    foot_jac: FloatArray,
    heel_jac: FloatArray,
) -> None:
    """Passive velocities ``qd_x = -op J_m qd_m``, the foot Jacobians over the measured joints
    (loops included, per leg: ``J_m + J_x dx/dq_m``) and the heel springs' sensitivities."""
    n_m = jac_loop.shape[1] - n_x
    chain_outputs_into(
        op, jac_loop, jac, n_x, qd_meas, foot_pts, n_meas_leg, heel_x, qd_x, foot_jac, heel_jac,
        np.empty((jac_loop.shape[0], n_m)), np.empty((n_x, n_m)),
    )  # fmt: skip


@njit(cache=True)
def chain_outputs_into(
    op: FloatArray,
    jac_loop: FloatArray,
    jac: FloatArray,
    n_x: int,
    qd_meas: FloatArray,
    foot_pts: NDArray[np.int64],
    n_meas_leg: int,
    heel_x: NDArray[np.int64],
    qd_x: FloatArray,
    foot_jac: FloatArray,
    heel_jac: FloatArray,
    jm: FloatArray,
    dxdm: FloatArray,
) -> None:
    """:func:`chain_outputs` with the workspaces ``jm`` (rows, n_m) and ``dxdm`` (n_x, n_m) (the
    same BLAS products, written in place: no allocation)."""
    jm[:, :] = jac_loop[:, n_x:]
    np.dot(op, jm, dxdm)
    for x in range(dxdm.shape[0]):
        for c in range(dxdm.shape[1]):
            dxdm[x, c] = -dxdm[x, c]
    np.dot(dxdm, qd_meas, qd_x)
    for leg in range(foot_pts.shape[0]):
        i = foot_pts[leg]
        c0 = n_meas_leg * leg
        for r in range(3):
            for c in range(n_meas_leg):
                s = jac[i, r, n_x + c0 + c]
                for x in range(n_x):
                    s += jac[i, r, x] * dxdm[x, c0 + c]
                foot_jac[leg, r, c] = s
        for c in range(n_meas_leg):
            heel_jac[leg, c] = dxdm[heel_x[leg], c0 + c]


@njit(cache=True)
def predict_residual(
    res: FloatArray,
    jac_loop: FloatArray,
    n_x: int,
    q_meas: FloatArray,
    qpos: FloatArray,
    meas_qadr: NDArray[np.int64],
) -> None:
    """``res += J_m (q_m - qpos[meas_qadr])``: the last solve's residual moved to new measured joints
    ``q_meas`` to first order (``J_m``: the loop Jacobian's measured columns ``jac_loop[:, n_x:]``, in
    ``meas_qadr``'s order; all hinges), before ``qpos`` takes them. :func:`newton_step` on it is the
    predictor step from the last solution (``dx = -op J_m dq_m``: the last solve's sensitivity)."""
    for r in range(res.shape[0]):
        s = res[r]
        for c in range(meas_qadr.shape[0]):
            s += jac_loop[r, n_x + c] * (q_meas[c] - qpos[meas_qadr[c]])
        res[r] = s


@njit(cache=True)
def newton_step(
    op: FloatArray, res: FloatArray, qpos: FloatArray, x_qadr: NDArray[np.int64], x_ball: NDArray[np.bool_]
) -> None:
    """``dx = -op res`` applied to ``qpos`` in place: a hinge adds its entry; a ball joint (three
    consecutive entries, local-frame rotation vector ``w``) multiplies its quaternion by
    ``exp(w / 2)`` on the right, as ``mj_integratePos``. ``x_qadr[i]`` is the qpos address of the
    joint of unknown ``i``; ``x_ball[i]`` marks the first unknown of a ball joint."""
    newton_step_into(op, res, qpos, x_qadr, x_ball, np.empty(op.shape[0]))


@njit(cache=True)
def newton_step_into(
    op: FloatArray, res: FloatArray, qpos: FloatArray, x_qadr: NDArray[np.int64], x_ball: NDArray[np.bool_],
    dx: FloatArray,
) -> None:  # fmt: skip
    """:func:`newton_step` with the step ``dx`` (n_x,) as workspace (no allocation: the fused
    estimator tick). ``op @ res`` and ``np.dot(op, res, dx)`` are the same BLAS ``gemv``; the
    negation is exact: the same step bit for bit (tests/test_cassie_closed_chain.py)."""
    np.dot(op, res, dx)
    for i in range(dx.shape[0]):
        dx[i] = -dx[i]
    i = 0
    n = dx.shape[0]
    while i < n:
        a = x_qadr[i]
        if x_ball[i]:
            w0, w1, w2 = dx[i], dx[i + 1], dx[i + 2]
            t = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            if t > 0.0:
                s = np.sin(0.5 * t) / t
                c = np.cos(0.5 * t)
            else:
                s, c = 0.5, 1.0
            e0, e1, e2, e3 = c, s * w0, s * w1, s * w2
            q0, q1, q2, q3 = qpos[a], qpos[a + 1], qpos[a + 2], qpos[a + 3]
            r0 = q0 * e0 - q1 * e1 - q2 * e2 - q3 * e3
            r1 = q0 * e1 + q1 * e0 + q2 * e3 - q3 * e2
            r2 = q0 * e2 - q1 * e3 + q2 * e0 + q3 * e1
            r3 = q0 * e3 + q1 * e2 - q2 * e1 + q3 * e0
            nrm = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)
            qpos[a], qpos[a + 1], qpos[a + 2], qpos[a + 3] = r0 / nrm, r1 / nrm, r2 / nrm, r3 / nrm
            i += 3
        else:
            qpos[a] += dx[i]
            i += 1


@njit(cache=True)
def foot_covariances(foot_jac: FloatArray, var: FloatArray, out: FloatArray) -> None:
    """Per leg ``J diag(var_leg) J^T`` (3, 3): the foot point's covariance from independent encoder
    variances ``var`` (2 x n_meas_leg,) [m^2]."""
    n = foot_jac.shape[2]
    for leg in range(foot_jac.shape[0]):
        for r in range(3):
            for c in range(3):
                s = 0.0
                for k in range(n):
                    s += foot_jac[leg, r, k] * var[n * leg + k] * foot_jac[leg, c, k]
                out[leg, r, c] = s


@njit(cache=True)
def _impedance(r: float, solimp: FloatArray, den_lo: float, den_hi: float) -> float:
    """MuJoCo's constraint impedance ``d(|r|)`` of ``solimp = (d0, dwidth, width, mid, power)``;
    ``den_lo = mid ** (power - 1)`` and ``den_hi = (1 - mid) ** (power - 1)`` (:func:`_denominators`:
    constant per ``solimp``, computed once a solve instead of once an evaluation: the same ``pow``
    of the same numbers, so the same bits)."""
    d0, dw, width, mid, power = solimp[0], solimp[1], solimp[2], solimp[3], solimp[4]
    x = abs(r) / width
    if x >= 1.0 or width <= 0.0:
        return dw
    y = x**power / den_lo if x <= mid else 1.0 - (1.0 - x) ** power / den_hi
    return d0 + y * (dw - d0)


@njit(cache=True)
def _denominators(solimp: FloatArray) -> tuple[float, float]:
    """``(mid ** (power - 1), (1 - mid) ** (power - 1))`` of :func:`_impedance`."""
    mid, power = solimp[3], solimp[4]
    return mid ** (power - 1.0), (1.0 - mid) ** (power - 1.0)


@njit(cache=True)
def _compliance(
    stretch: float, weight: float, stiffness: float, solimp: FloatArray, den_lo: float, den_hi: float
) -> float:
    """``c = (1 - d) b / (d^2 K)`` [m/N] of a soft constraint at ``stretch`` [m] (see
    :func:`compliant_loops`; ``den_lo``, ``den_hi``: :func:`_denominators`)."""
    d = _impedance(stretch, solimp, den_lo, den_hi)
    return (1.0 - d) / (d * d) * weight / stiffness


@njit(cache=True)
def _stretch(
    f: float, weight: float, stiffness: float, solimp: FloatArray, s0: float, den_lo: float, den_hi: float
) -> float:
    """The stretch ``s`` [m] solving ``phi(s) = s - c(s) f = 0`` (``phi`` increases with ``s``, root in
    ``[0, c(0) f]``): Newton from ``s0`` (the previous solve's stretch) with ``dc/ds`` by a central
    difference, kept inside the bracket (a bisection step where Newton leaves it), to ``|phi| <
    1e-13 m``. (Bisection alone took 40 impedance evaluations per loop and solve.)"""
    lo, hi = 0.0, _compliance(0.0, weight, stiffness, solimp, den_lo, den_hi) * f
    if hi <= 0.0:
        return 0.0
    s = min(max(s0, lo), hi)
    h = 1e-7
    for _ in range(60):
        phi = s - _compliance(s, weight, stiffness, solimp, den_lo, den_hi) * f
        if phi > 0.0:
            hi = s
        else:
            lo = s
        if abs(phi) < 1e-13 or hi - lo < 1e-13:
            break
        sm = max(s - h, 0.0)
        dcds = (
            _compliance(s + h, weight, stiffness, solimp, den_lo, den_hi)
            - _compliance(sm, weight, stiffness, solimp, den_lo, den_hi)
        ) / (s + h - sm)
        dphi = 1.0 - f * dcds
        step = s - phi / dphi if dphi > 0.0 else -1.0
        s = step if lo < step < hi else 0.5 * (lo + hi)
    return s


@njit(cache=True)
def compliant_loops(
    pts: FloatArray,
    xanchor: FloatArray,
    qpos: FloatArray,
    loop: NDArray[np.int64],
    ball_jnt: NDArray[np.int64],
    heel_col: NDArray[np.int64],
    heel_qadr: NDArray[np.int64],
    k_heel: FloatArray,
    heel_ref: FloatArray,
    weight: FloatArray,
    stiffness: float,
    solimp: FloatArray,
    res: FloatArray,
    jac_loop: FloatArray,
    stretch_state: FloatArray,
) -> float:
    """The achilles loops as the model's soft ``connect`` equalities hold them (quasi-static): the
    residuals become ``g = r + c lambda u`` and the heel columns ``dr/dq_h + c (k_h / a) u``.

    Per leg ``i``: ``u`` is the achilles rod's unit axis (ball centre -> rod anchor; the ball's balance
    makes the rod a two-force member), ``a = u . dr/dq_h`` the heel spring's moment arm [m], the rod
    force ``lambda = k_h (q_h - q_ref) / a`` [N] (the heel spring's balance
    ``(dr/dq_h)^T f = k_h (q_h - q_ref)``, ``q_ref`` = ``heel_ref``) and the
    constraint's compliance ``c = (1 - d) b / (d^2 K)`` [m/N] from MuJoCo's steady state of a soft
    constraint (``a = a_ref - R f = 0`` with ``a_ref = -B v - K d r``, ``v = 0``, and ``R = (1 - d) / d
    diagApprox``, so ``r = -R f / (K d)``): ``stiffness`` = ``K``, ``weight[i]`` =
    ``b`` (the two bodies' translational inverse weights), ``d`` the impedance at the stretch ``s``,
    which solves ``s = c(s) |lambda|`` (:func:`_stretch`, from ``stretch_state[i]``, which is
    overwritten with the solution); the heel column's term uses ``ds/d|lambda| =
    c / (1 - |lambda| dc/ds)`` so that Newton converges quadratically. Returns ``max |g|`` over all
    loop rows [m]."""
    den_lo, den_hi = _denominators(solimp)
    for i in range(loop.shape[0]):
        e = loop[i]
        p = pts[2 * e]
        b = ball_jnt[i]
        u0, u1, u2 = p[0] - xanchor[b, 0], p[1] - xanchor[b, 1], p[2] - xanchor[b, 2]
        n = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        u0, u1, u2 = u0 / n, u1 / n, u2 / n
        hc = heel_col[i]
        r0 = 3 * e
        a = jac_loop[r0, hc] * u0 + jac_loop[r0 + 1, hc] * u1 + jac_loop[r0 + 2, hc] * u2
        lam = k_heel[i] * (qpos[heel_qadr[i]] - heel_ref[i]) / a
        # the stretch s solves s = c(s) |lambda| (s - c(s) |lambda| increases with s)
        f = abs(lam)
        stretch = _stretch(f, weight[i], stiffness, solimp, stretch_state[i], den_lo, den_hi)
        stretch_state[i] = stretch
        c = _compliance(stretch, weight[i], stiffness, solimp, den_lo, den_hi)
        # ds/d|lambda| = c / (1 - |lambda| dc/ds) (implicit), dc/ds by a central difference
        h = 1e-7
        dcds = (
            _compliance(stretch + h, weight[i], stiffness, solimp, den_lo, den_hi)
            - _compliance(max(stretch - h, 0.0), weight[i], stiffness, solimp, den_lo, den_hi)
        ) / (stretch + h - max(stretch - h, 0.0))
        g = c / (1.0 - f * dcds) * k_heel[i] / a
        res[r0] += c * lam * u0
        res[r0 + 1] += c * lam * u1
        res[r0 + 2] += c * lam * u2
        jac_loop[r0, hc] += g * u0
        jac_loop[r0 + 1, hc] += g * u1
        jac_loop[r0 + 2, hc] += g * u2
    worst = 0.0
    for r in range(res.shape[0]):
        worst = max(worst, abs(res[r]))
    return worst
