"""The CLF-QP of one control tick: built as an inspectable, solver-neutral :class:`QPProblem`.

Solved by any :class:`hlip.wbc.solvers.QPSolver` (ProxQP by default, OSQP; :mod:`hlip.wbc.solvers`).

Dynamics (MuJoCo's, full model): ``M qdd + h = B tau + Jc^T f + Jh^T lam`` with
``h = qfrc_bias - qfrc_passive``. The holonomic rows ``Jh`` are the 12 loop-closure rows (the four
``connect`` equalities) and 4 rows ``qdd_spring = 0``: inside the QP the springs are rigid (the
outputs would otherwise have relative degree 4 through the springs; dairlib and the seed authors' later
code do the same), while the simulation keeps them compliant and the outputs are measured with the
actual spring deflections.

Variable elimination: ``qdd`` and the loop/spring forces ``lam`` are solved in closed form from
``[[M, -Jh^T], [Jh, 0]] [qdd; lam] = [B tau + Jc^T f - h; -Jhdot qd]``, so both are affine in
``z = [tau, f, delta]`` and the QP is over the 10 motor torques, the stance contact forces (5 per
foot: toe x, y, z and heel z, lateral -- the toe-heel pair as a line contact without the redundant
along-axis heel row) and the CLF slack: 16 variables in SSP, 21 in DSP.

Constraints: stance contact acceleration ``Jc qdd + Jcdot qd = 0`` (no slip, equality); friction
pyramid ``|f_t| <= mu f_n`` and ``f_n >= 0`` per point; torque limits; CLF decrease
``LfV + LgV mu <= -c3 sum V_i / eps_i + delta`` with ``mu = yddot - yddot_d``. Cost: torques,
the slack, tracking of the CLF's own PD law ``mu_pd`` (a light regularization toward the CARE's LQR
law) and a small weight on the contact forces.

Size: about 620 lines, over the ~600 guideline: the problem with its accelerations evaluated on
access, its inputs, the preallocated buffers and the build in its three forms (dense, Schur, one
compiled call with the solve) and the result in one module, since the compiled kernels share the
buffers' layout.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from hlip.errors import InvalidParameter
from hlip.wbc import kernels
from hlip.wbc.clf import care_solution

__all__ = [
    "CLF_ACTIVE_TOL",
    "QPInputs",
    "QPProblem",
    "QPResult",
    "QPWeights",
    "QPWorkspace",
    "build_and_solve",
    "build_qp",
    "make_result",
    "prepare_compiled_build",
    "solve_closed_loop_dynamics",
]

FloatArray = NDArray[np.float64]
INF = 1e20
CLF_ACTIVE_TOL = 1e-4  # margin (relative to max(1, |bound|)) below which the CLF row is active


@dataclass(frozen=True)
class QPWeights:
    """Cost weights and constants of the CLF-QP (SI units)."""

    torque: float = 1e-4  # per (N m)^2
    slack: float = 10.0  # per (CLF slack)^2
    slack_linear: float = 10.0
    tracking: float = 1.0  # per (m/s^2)^2 or (rad/s^2)^2, times the per-output weight
    force: float = 1e-7  # per N^2
    mu_friction: float = 0.6  # friction coefficient used in the pyramid (the model's is 1.0)
    min_normal_force_n: float = 0.0
    # "tracking": the cost tracks the CLF's own LQR law mu_pd (which meets the CLF decrease by
    # construction, so the CLF row is inert: an inverse-dynamics tracking QP); "clf": the seed's
    # CLF-QP, cost on the output effort |W^1/2 mu|^2 (W_i = tracking * w_i * eps_i / eps_max, so the
    # min-norm direction is the LQR law's), torques and slack: the CLF decrease row drives the outputs
    formulation: Literal["tracking", "clf"] = "tracking"
    # "clf" only: the required decrease c3 clf_rate sum V_i / eps_i (c3 = 0.366 alone is 3-6x slower
    # than the LQR law's own decrease, 1.15 / eps for a pure position error, 2.31 / eps for a pure
    # velocity error: the outputs lagged and gait 1 fell; 4 puts it at 1.46 / eps, between the two)
    # and the slack weight (10 let the QP buy slack instead of effort)
    clf_rate: float = 4.0
    clf_slack: float = 1000.0

    def __post_init__(self) -> None:
        if self.formulation not in ("tracking", "clf"):
            raise InvalidParameter("qp", self.formulation, "'clf' or 'tracking'")
        for name in ("clf_rate", "clf_slack"):
            x = getattr(self, name)
            if not (x > 0 and math.isfinite(x)):
                raise InvalidParameter(name, x, "a finite number > 0")


@dataclass
class QPInputs:
    """Everything one tick of the QP needs (built by the controller from the kinematic state).

    Attributes:
        mass_matrix, bias_nm: M (nv, nv) and h (nv,).
        actuation: B (nv, nu), joint-side torques to generalized forces.
        jac_holonomic, jdqd_holonomic: Jh (nh, nv) and Jhdot qd (nh,) (loops + rigid springs).
        jac_contact, jdqd_contact: Jc (nc, nv) and Jcdot qd (nc,) of the stance contact rows.
        contact_points: per contact point ``(row offset, kind)`` with kind 3 (x, y, z rows) or 2
            (normal z, lateral rows).
        jac_outputs, jdqd_outputs: Output Jacobian (ny, nv) and Jdot qd (ny,).
        e, edot: Output errors y - y_d, ydot - ydot_d; yddot_d: desired output accelerations.
        eps: Per-output CLF convergence parameters [s]; output_weights: tracking weights (ny,).
        torque_limits_nm: |tau| bounds (nu,); torque_weights: per-torque weight multipliers (nu,).
        mass_solve: Optional ``Y -> Y M^-1`` on rows (k, nv) (MuJoCo's sparse factorization of M);
            when given, the closed form uses the Schur complement on the holonomic rows instead of a
            dense solve of the full KKT matrix.
        mass_solve_c: Optional ``(qLD, qLDiagInv, structure)``: MuJoCo's sparse factor of M at
            this tick (views of the ``MjData``'s arrays) and its sparsity
            (:func:`hlip.wbc.kernels.mass_structure`), from which a solver with a compiled build
            (:func:`build_and_solve`) solves the stacked right-hand sides in compiled code
            (:func:`hlip.wbc.kernels.ldl_solve_t`); ``mass_solve`` must give the same ``Y M^-1``
            (the controller's does, by the same kernel). Views of the tick's live data: clear it
            (``dataclasses.replace(inputs, mass_solve_c=None)``) to solve a kept copy.
    """

    mass_matrix: FloatArray
    bias_nm: FloatArray
    actuation: FloatArray
    jac_holonomic: FloatArray
    jdqd_holonomic: FloatArray
    jac_contact: FloatArray
    jdqd_contact: FloatArray
    contact_points: list[tuple[int, int]]
    jac_outputs: FloatArray
    jdqd_outputs: FloatArray
    e: FloatArray
    edot: FloatArray
    yddot_d: FloatArray
    eps: FloatArray
    output_weights: FloatArray
    torque_limits_nm: FloatArray
    torque_weights: FloatArray
    weights: QPWeights = field(default_factory=QPWeights)
    mass_solve: Callable[[FloatArray], FloatArray] | None = None
    mass_solve_c: tuple[FloatArray, FloatArray, NDArray[np.int64]] | None = None


def _mass_solve_rows(inp: QPInputs, buf: _Buffers) -> FloatArray:
    """``X = Y M^-1`` for the stacked rows ``Y = [B^T; Jc; -h; Jh]`` (in ``buf.Y``) with
    ``inp.mass_solve``: the right-hand sides of the Schur complement (:func:`_schur_maps`). ``B^T``
    is copied when a new actuation array is passed (it is the robot's constant)."""
    assert inp.mass_solve is not None
    nu, nc = inp.actuation.shape[1], inp.jac_contact.shape[0]
    nr = nu + nc + 1
    Y = buf.Y
    if buf.actuation is not inp.actuation:
        Y[:nu] = inp.actuation.T
        buf.actuation = inp.actuation
    Y[nu : nu + nc] = inp.jac_contact
    np.negative(inp.bias_nm, out=Y[nu + nc])
    Y[nr:] = inp.jac_holonomic
    return inp.mass_solve(Y)


def _schur_maps(inp: QPInputs, buf: _Buffers | None = None) -> tuple[FloatArray, FloatArray]:
    """Schur complement on the holonomic rows with ``inp.mass_solve``: ``[qdd_z | qdd_0]`` (nv,
    nu + nc + 1) and ``[lam_z | lam_0]`` (nh, nu + nc + 1), the last column the offset (into
    ``buf``'s arrays when given).

    ``qdd = M^-1 (r + Jh^T lam)``, ``(Jh M^-1 Jh^T) lam = -Jhdot qd - Jh M^-1 r`` for the right-hand
    sides ``r`` = columns of B, of Jc^T and ``-h``; all ``M^-1`` products in one ``mass_solve`` of the
    stacked rows, the symmetric positive definite Schur system by one Cholesky solve.
    """
    nh, nv = inp.jac_holonomic.shape
    nu, nc = inp.actuation.shape[1], inp.jac_contact.shape[0]
    nr = nu + nc + 1
    if buf is None:
        buf = _Buffers(nu, nc, inp.jac_outputs.shape[0], nh, nv, 0)
    X = _mass_solve_rows(inp, buf)
    kernels.schur_maps(X, buf.Y[nr:], inp.jdqd_holonomic, nr, buf.qdd, buf.lam, buf.work)
    return buf.qdd, buf.lam


def solve_closed_loop_dynamics(inp: QPInputs) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Closed-form constrained dynamics: ``qdd = Qz z + q0`` and ``lam = Lz z + l0`` for
    ``z = [tau, f]`` (no slack column)."""
    M, Jh = inp.mass_matrix, inp.jac_holonomic
    nv, nh = M.shape[0], Jh.shape[0]
    nu, nc = inp.actuation.shape[1], inp.jac_contact.shape[0]
    if inp.mass_solve is not None:
        qdd, lam = _schur_maps(inp)
        return qdd[:, :-1], qdd[:, -1], lam[:, :-1], lam[:, -1]
    K = np.zeros((nv + nh, nv + nh))
    K[:nv, :nv] = M
    K[:nv, nv:] = -Jh.T
    K[nv:, :nv] = Jh
    rhs = np.zeros((nv + nh, nu + nc + 1))
    rhs[:nv, :nu] = inp.actuation
    rhs[:nv, nu : nu + nc] = inp.jac_contact.T
    rhs[:nv, -1] = -inp.bias_nm
    rhs[nv:, -1] = -inp.jdqd_holonomic
    X = np.linalg.solve(K, rhs)
    return X[:nv, :-1], X[:nv, -1], X[nv:, :-1], X[nv:, -1]


@dataclass
class QPProblem:
    """``min 1/2 z^T H z + g^T z`` s.t. ``A z = b``, ``lo <= C z <= u``, ``lb <= z <= ub``.

    ``z = [tau (nu), f (nc), delta (1)]``; ``lam = lam_map z + lam_offset`` recovers the holonomic
    forces and ``qdd = qdd_map z + qdd_offset`` (or :meth:`qdd_of`) the eliminated accelerations.
    ``clf_row`` is the index of the CLF row in C. The build by the Schur complement does not form
    the ``qdd`` map (it projects ``M^-1 [R; Jh]^T`` directly, :func:`hlip.wbc.kernels.
    schur_assemble`): it keeps that matrix as ``minv_t`` and the accelerations are evaluated from it
    on access; the dense build keeps its maps in ``dense_qdd``.
    """

    H: FloatArray
    g: FloatArray
    A: FloatArray
    b: FloatArray
    C: FloatArray
    lo: FloatArray
    u: FloatArray
    lb: FloatArray
    ub: FloatArray
    nu: int
    nc: int
    lam_map: FloatArray
    lam_offset: FloatArray
    V: float
    clf_row: int
    build_s: float
    minv_t: FloatArray | None = None  # M^-1 [B^T; Jc; -h; Jh]^T (nv, nr + nh), Schur build
    dense_qdd: tuple[FloatArray, FloatArray] | None = None  # (qdd map, offset), dense build

    @property
    def n(self) -> int:
        """Number of decision variables."""
        return self.H.shape[0]

    def _qdd_full(self) -> FloatArray:
        """``[qdd_z | qdd_0]`` (nv, nr): ``XT_R + XT_h [lam_z | lam_0]`` of the Schur build."""
        XT = self.minv_t
        assert XT is not None
        nr = self.lam_map.shape[1]
        lam = self.lam_map.copy()
        lam[:, -1] = self.lam_offset
        return XT[:, :nr] + XT[:, nr:] @ lam

    @property
    def qdd_map(self) -> FloatArray:
        """``qdd`` as an affine map of ``z``: (nv, n), the slack column zero (a new array per access
        in the Schur build)."""
        if self.dense_qdd is not None:
            return self.dense_qdd[0]
        q = self._qdd_full()
        q[:, -1] = 0.0
        return q

    @property
    def qdd_offset(self) -> FloatArray:
        """The map's offset ``qdd(z = 0)`` (nv,)."""
        if self.dense_qdd is not None:
            return self.dense_qdd[1]
        return self._qdd_full()[:, -1].copy()

    def qdd_of(self, z: FloatArray) -> FloatArray:
        """The accelerations of the solution ``z``: ``qdd_map z + qdd_offset`` (in the Schur build
        ``XT_R [z; 1] + XT_h lam(z)`` from ``minv_t``, without forming the map)."""
        if self.dense_qdd is not None or self.minv_t is None:
            return self.qdd_map @ z + self.qdd_offset
        XT = self.minv_t
        nr = self.lam_map.shape[1]
        ze = np.asarray(z, float).copy()
        ze[-1] = 1.0  # the slack's column holds the offsets
        lam = self.lam_map[:, :-1] @ ze[:-1] + self.lam_offset
        return XT[:, :nr] @ ze + XT[:, nr:] @ lam


@lru_cache(maxsize=16)
def _friction_rows(
    contact_points: tuple[tuple[int, int], ...], nu: int, n: int, mu: float
) -> tuple[FloatArray, NDArray[np.int64]]:
    """Friction pyramid rows ``+-f_t - mu f_n <= 0`` and the indices of the normal forces."""
    rows: list[FloatArray] = []
    normals: list[int] = []
    for off, kind in contact_points:
        zn = nu + off + (2 if kind == 3 else 0)
        normals.append(zn)
        tangents = [nu + off, nu + off + 1] if kind == 3 else [nu + off + 1]
        for it in tangents:
            for sgn in (1.0, -1.0):
                r = np.zeros(n)
                r[it] = sgn
                r[zn] = -mu
                rows.append(r)
    F = np.array(rows)
    F.flags.writeable = False
    return F, np.array(normals, dtype=np.int64)


@lru_cache(maxsize=16)
def _constant_rows(
    contact_points: tuple[tuple[int, int], ...], nu: int, n: int, mu: float, min_normal: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """What is constant for a contact set: friction rows F, lower bounds of the rows ``C z``
    (friction and CLF), upper bounds template (zeros), and the bound templates lb / ub (torque
    entries to be filled; normal forces >= ``min_normal``, slack >= 0). Read-only."""
    F, normals = _friction_rows(contact_points, nu, n, mu)
    lo = np.full(F.shape[0] + 1, -INF)
    u0 = np.zeros(F.shape[0] + 1)
    lb = np.full(n, -INF)
    ub = np.full(n, INF)
    lb[normals] = min_normal
    lb[-1] = 0.0
    for a in (lo, u0, lb, ub):
        a.flags.writeable = False
    return F, lo, u0, lb, ub


class _Buffers:
    """The arrays of one problem shape (see :class:`QPWorkspace`)."""

    __slots__ = (
        "A", "C", "H", "XT", "Y", "actuation", "b", "diag", "diag_of", "g", "l0", "lam", "lb",
        "limits_of", "lo", "problem", "q0", "qdd", "u", "ub", "work",
    )  # fmt: skip

    def __init__(self, nu: int, nc: int, ny: int, nh: int, nv: int, nf: int) -> None:
        n = nu + nc + 1
        self.Y = np.empty((n + nh, nv))  # the right-hand sides [B^T; Jc; -h] and Jh, stacked
        self.XT = np.empty((nv, n + nh))  # M^-1 Y^T: what the build kernel reads (schur_assemble)
        self.lo: FloatArray | None = None  # the rows' lower bounds (read-only, _constant_rows)
        self.qdd, self.lam = np.empty((nv, n)), np.empty((nh, n))
        self.H, self.g, self.A, self.b = np.empty((n, n)), np.empty(n), np.empty((nc, n)), np.empty(nc)
        self.C, self.u = np.empty((nf + 1, n)), np.zeros(nf + 1)
        self.q0, self.l0 = np.empty(nv), np.empty(nh)
        self.lb, self.ub, self.diag = np.empty(n), np.empty(n), np.empty(n)
        # the compiled build's and solve's work arrays (kernels.work_size: nothing allocated per tick)
        self.work = np.empty(kernels.work_size(nu, nc, nh, ny, nf + 1))
        self.problem: QPProblem | None = None
        self.actuation: FloatArray | None = None  # the B whose transpose Y holds
        self.diag_of: tuple[FloatArray, QPWeights] | None = None  # what diag was built from
        self.limits_of: FloatArray | None = None  # the torque limits lb / ub hold


class QPWorkspace:
    """Preallocated arrays of :func:`build_qp`, one set per problem shape (contact set, numbers of
    outputs, holonomic rows and DOFs): a controller passes its own workspace to every build so that
    no array is allocated per tick. The :class:`QPProblem` a build returns, and its arrays, are
    overwritten by the next build of the same shape with the same workspace (deep-copy it to keep it).
    """

    def __init__(self) -> None:
        self._sets: dict[tuple[object, ...], _Buffers] = {}

    def buffers(
        self, key: tuple[object, ...], nu: int, nc: int, ny: int, nh: int, nv: int, nf: int
    ) -> _Buffers:
        """The buffers of ``key`` (created on first use)."""
        buf = self._sets.get(key)
        if buf is None:
            buf = self._sets[key] = _Buffers(nu, nc, ny, nh, nv, nf)
        return buf


def _prepare(inp: QPInputs, workspace: QPWorkspace | None) -> tuple[_Buffers, tuple[object, ...], int]:
    """The Python part of a build before its kernel: the buffers of the problem's shape, the cost
    diagonal and the bounds (filled when their source arrays change), and the arguments of
    :func:`hlip.wbc.kernels.schur_assemble` after its first three (``X``, ``Jh``, ``jdqd_h``):
    ``(lam, Jy, ..., C, l0, work)``; returns (buffers, those arguments, n)."""
    w = inp.weights
    nu, nc = inp.actuation.shape[1], inp.jac_contact.shape[0]
    n = nu + nc + 1
    ny, nv = inp.jac_outputs.shape
    nh = inp.jac_holonomic.shape[0]
    cp = tuple(inp.contact_points)
    F, lo, _, lb0, ub0 = _constant_rows(cp, nu, n, w.mu_friction, w.min_normal_force_n)
    if workspace is None:
        buf = _Buffers(nu, nc, ny, nh, nv, F.shape[0])
    else:
        buf = workspace.buffers((cp, nu, ny, nh, nv), nu, nc, ny, nh, nv, F.shape[0])
    P, c3 = care_solution()
    diag = buf.diag
    of = buf.diag_of
    if of is None or of[0] is not inp.torque_weights or of[1] is not w:  # another array or weights
        np.multiply(inp.torque_weights, w.torque, out=diag[:nu])
        diag[nu : nu + nc] = w.force
        diag[-1] = w.clf_slack if w.formulation == "clf" else w.slack
        # kept only for read-only torque weights (the controller's): a writeable array may change
        buf.diag_of = (inp.torque_weights, w) if not inp.torque_weights.flags.writeable else None
    if w.formulation == "clf":
        w_out = w.tracking * inp.output_weights * (inp.eps / float(np.max(inp.eps)))
        pd_ref = 0.0
    else:
        w_out, pd_ref = (inp.output_weights if w.tracking == 1.0 else w.tracking * inp.output_weights), 1.0
    jy, jc = inp.jac_outputs, inp.jac_contact
    jy = jy if jy.flags.c_contiguous else np.ascontiguousarray(jy)
    jc = jc if jc.flags.c_contiguous else np.ascontiguousarray(jc)
    c3_row = c3 * (w.clf_rate if w.formulation == "clf" else 1.0)
    lb, ub = buf.lb, buf.ub
    if buf.problem is None:  # constant entries, once per buffer set
        lb[:], ub[:] = lb0, ub0
    if buf.limits_of is not inp.torque_limits_nm:
        np.negative(inp.torque_limits_nm, out=lb[:nu])
        ub[:nu] = inp.torque_limits_nm
        # kept only for a read-only array (the controller's): a writeable one may change in place
        buf.limits_of = inp.torque_limits_nm if not inp.torque_limits_nm.flags.writeable else None
    args = (
        buf.lam, jy, inp.jdqd_outputs, inp.yddot_d, jc, inp.jdqd_contact, inp.e, inp.edot,
        inp.eps, w_out, diag, w.slack_linear, float(P[0, 0]), float(P[0, 1]), float(P[1, 1]),
        c3_row, F, pd_ref, buf.H, buf.g, buf.A, buf.b, buf.C, buf.l0, buf.work,
    )  # fmt: skip
    buf.lo = lo
    return buf, args, n


def _problem(
    buf: _Buffers,
    inp: QPInputs,
    workspace: QPWorkspace | None,
    V: float,
    minv_t: FloatArray | None,
    dense_qdd: tuple[FloatArray, FloatArray] | None = None,
) -> QPProblem:
    """The :class:`QPProblem` on ``buf``'s arrays after the kernel (created once per buffer set);
    ``minv_t`` / ``dense_qdd``: what its accelerations are evaluated from (:class:`QPProblem`)."""
    p = buf.problem
    if p is None or workspace is None or p.lam_map is not buf.lam:
        nu, nc = inp.actuation.shape[1], inp.jac_contact.shape[0]
        assert buf.lo is not None  # (set by _prepare)
        p = QPProblem(
            H=buf.H,
            g=buf.g,
            A=buf.A,
            b=buf.b,
            C=buf.C,
            lo=buf.lo,
            u=buf.u,
            lb=buf.lb,
            ub=buf.ub,
            nu=nu,
            nc=nc,
            lam_map=buf.lam,  # the kernel zeroed its offset (slack) column in place
            lam_offset=buf.l0,
            V=float(V),
            clf_row=buf.C.shape[0] - 1,
            build_s=0.0,
        )
        buf.problem = p
    else:
        p.V = float(V)
    p.minv_t, p.dense_qdd = minv_t, dense_qdd
    return p


def prepare_compiled_build(
    inp: QPInputs, workspace: QPWorkspace
) -> tuple[_Buffers, tuple[object, ...], QPProblem]:
    """What a caller's own compiled build + solve of ``inp``'s problem shape needs, once: the
    workspace's buffers of that shape with the constant parts filled (the cost diagonal, the bounds,
    ``B^T`` in the stacked rows ``Y``), the arguments of :func:`hlip.wbc.kernels.schur_assemble`
    after its first three (as :func:`build_and_solve` passes them) and the :class:`QPProblem` on
    those buffers (its ``V`` to be set per solve). The buffers stay valid for every later problem
    of the shape whose inputs are the same arrays (the fused tick of
    :mod:`hlip.robots.cassie.tick_kernels`, one workspace per domain and stance)."""
    buf, args, _ = _prepare(inp, workspace)
    nu = inp.actuation.shape[1]
    buf.Y[:nu] = inp.actuation.T
    buf.actuation = inp.actuation
    return buf, args, _problem(buf, inp, workspace, 0.0, buf.XT)


def build_qp(inp: QPInputs, workspace: QPWorkspace | None = None) -> QPProblem:
    """Assemble the CLF-QP (see the module docstring); into ``workspace``'s arrays when given (the
    problem is then overwritten by the next build of its shape, see :class:`QPWorkspace`)."""
    t0 = time.perf_counter()
    buf, args, n = _prepare(inp, workspace)
    if inp.mass_solve is not None:
        # [qdd_z | qdd_0]: the offset sits in the slack's column, zeroed by the kernel (qdd has no
        # slack term); the Schur complement and the assembly in one compiled call
        buf.XT[:] = _mass_solve_rows(inp, buf).T
        u_clf, V = kernels.schur_assemble(buf.XT, buf.Y[n:], inp.jdqd_holonomic, *args)
        minv_t, dense = buf.XT, None
    else:
        Qz, q0_, Lz, l0_ = solve_closed_loop_dynamics(inp)
        # the maps of this build (not the buffers': a problem built without mass_solve owns them)
        buf.qdd = np.ascontiguousarray(np.column_stack((Qz, q0_)))
        buf.lam = np.ascontiguousarray(np.column_stack((Lz, l0_)))
        dense_args = (buf.qdd, buf.lam, *args[1:-2], buf.q0, buf.l0, buf.work)
        u_clf, V = kernels.qp_assemble(*dense_args)
        minv_t, dense = None, (buf.qdd, buf.q0)
    buf.u[-1] = u_clf
    p = _problem(buf, inp, workspace, V, minv_t, dense)
    p.build_s = time.perf_counter() - t0
    return p


def build_and_solve(
    inp: QPInputs,
    workspace: QPWorkspace | None,
    solver: object,
    fallback_tau_nm: FloatArray | None = None,
) -> QPResult:
    """:func:`build_qp` then ``solver.solve``, the same answer bit for bit; in one compiled call
    (mass solve of the stacked rows, Schur complement, assembly and solve) when ``inp`` has
    ``mass_solve_c`` and the solver a compiled build (:class:`hlip.wbc.solvers.base.FusedQPSolver`:
    ``fused_kernel``, called with the arguments below). The result's ``build_s`` is the Python part
    of the build, its ``solve_s`` the compiled call (the mass solve and assembly included)."""
    kernel = getattr(solver, "fused_kernel", None)
    if kernel is None or inp.mass_solve_c is None:
        p = build_qp(inp, workspace)
        return solver.solve(p, fallback_tau_nm=fallback_tau_nm)  # type: ignore[attr-defined]
    t0 = time.perf_counter()
    buf, args, _ = _prepare(inp, workspace)
    nu = inp.actuation.shape[1]
    Y = buf.Y
    if buf.actuation is not inp.actuation:
        Y[:nu] = inp.actuation.T
        buf.actuation = inp.actuation
    qld, dinv, structure = inp.mass_solve_c
    t1 = time.perf_counter()
    _, V, z, status, iters, finite = kernel(
        qld, dinv, structure, Y, buf.XT, nu, inp.jac_contact, inp.bias_nm, inp.jac_holonomic,
        inp.jdqd_holonomic, *args[:-1], buf.u, buf.lo, buf.lb, buf.ub, buf.work, solver.tol, solver.max_iter,  # type: ignore[attr-defined]
        solver.eliminate_contacts,  # type: ignore[attr-defined]
    )  # fmt: skip
    t2 = time.perf_counter()
    p = _problem(buf, inp, workspace, V, buf.XT)
    p.build_s = t1 - t0
    status_text = solver.status_text(status)  # type: ignore[attr-defined]
    return make_result(p, z, status == 0, status_text, int(iters), t2 - t1, fallback_tau_nm, finite)


@dataclass(frozen=True)
class QPResult:
    """Solution of one tick with its residuals.

    Attributes:
        ok: Solved to tolerance (else ``tau`` is the fallback).
        status: Solver status text ("solved", "max-iter", "primal-infeasible", ..., or "fallback:...").
        z, tau_nm, f_n, delta: Solution, torques [N m], contact forces [N], CLF slack.
        qdd: Generalized accelerations implied by the solution.
        eq_residual: max |A z - b| (contact acceleration residual [m/s^2]).
        ineq_violation: max violation of the friction/CLF rows and of the bounds.
        iterations, solve_s, build_s: solver iterations and timings [s].
    """

    ok: bool
    status: str
    z: FloatArray
    tau_nm: FloatArray
    f_n: FloatArray
    delta: float
    iterations: int
    solve_s: float
    build_s: float
    problem: QPProblem

    # The residuals are evaluated on access (they are not needed to apply the torques).
    @cached_property
    def qdd(self) -> FloatArray:
        """Generalized accelerations implied by the solution."""
        return self.problem.qdd_of(self.z)

    @cached_property
    def clf_margin(self) -> float:
        """Upper bound minus value of the CLF row (0 when the row is active, > 0 when slack)."""
        p = self.problem
        return float(p.u[p.clf_row] - p.C[p.clf_row] @ self.z)

    @property
    def clf_active(self) -> bool:
        """Whether the CLF decrease row is active (margin within CLF_ACTIVE_TOL of the row's scale; the
        solver's eps_abs is 1e-5)."""
        u = float(self.problem.u[self.problem.clf_row])
        return self.ok and self.clf_margin <= CLF_ACTIVE_TOL * max(1.0, abs(u))

    @cached_property
    def eq_residual(self) -> float:
        """max |A z - b|: the contact acceleration residual [m/s^2]."""
        p = self.problem
        return float(np.abs(p.A @ self.z - p.b).max()) if p.A.shape[0] else 0.0

    @cached_property
    def ineq_violation(self) -> float:
        """Largest violation of the friction / CLF rows and of the bounds (0 when feasible)."""
        p, z = self.problem, self.z
        cz = p.C @ z
        return float(np.max(np.concatenate((cz - p.u, p.lo - cz, z - p.ub, p.lb - z)), initial=0.0))


def make_result(
    p: QPProblem,
    z: FloatArray,
    solved: bool,
    status: str,
    iterations: int,
    solve_s: float,
    fallback_tau_nm: FloatArray | None,
    finite: bool | None = None,
) -> QPResult:
    """The :class:`QPResult` of a solver's answer ``z``; when not ``solved`` (or ``z`` not finite)
    the torques are ``fallback_tau_nm`` (zeros when None) clipped to the limits, ``ok=False`` and the
    status is prefixed ``fallback:``. Shared by every solver adapter so that they agree. ``finite``:
    whether ``z`` is finite, when the caller knows (else checked here)."""
    if finite is None:
        finite = math.isfinite(float(z.sum()))
    ok = solved and bool(finite)
    nu = p.nu
    if not ok:
        tau = np.zeros(nu) if fallback_tau_nm is None else np.asarray(fallback_tau_nm, float)
        z = np.concatenate([np.clip(tau, p.lb[:nu], p.ub[:nu]), np.zeros(p.nc + 1)])
        status = f"fallback:{status}"
    # the frozen dataclass's fields set at once (its generated __init__ sets them one by one through
    # object.__setattr__, ~1 us of the tick; QPResult has no __post_init__ to skip)
    r = object.__new__(QPResult)
    r.__dict__.update(
        ok=ok,
        status="solved" if ok else status,
        z=z,
        tau_nm=z[:nu].copy(),
        f_n=z[nu : nu + p.nc].copy(),
        delta=float(z[-1]),
        iterations=iterations,
        solve_s=solve_s,
        build_s=p.build_s,
        problem=p,
    )
    return r
