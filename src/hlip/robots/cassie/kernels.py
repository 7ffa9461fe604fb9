"""Compiled (numba) kinematics kernels of Cassie's controller tick.

Every 0.5 ms tick evaluates the same small dense algebra: point Jacobians from MuJoCo's ``cdof``,
loop-closure and contact rows and the output rows (this module, Cassie's points and output set);
the Schur complement of the holonomic constraints and the CLF-QP matrices are the robot-agnostic
kernels of :mod:`hlip.wbc.kernels`. Written with numpy, the tick is dominated by the per-call
overhead of a few hundred small array operations (a microsecond each); these kernels do the same
arithmetic in loops compiled by numba (``cache=True``: compiled once per machine, then loaded from
``__pycache__``).

Each kernel is checked against the numpy / per-output reference implementations in the tests
(tests/test_cassie_outputs.py, tests/test_cassie_qp.py, tests/test_cassie_kernels.py). Conventions
follow MuJoCo: ``cdof`` and ``cvel`` / ``cacc`` are spatial vectors ``[angular; linear]`` about the
root subtree's COM ``subtree_com[root]``; a point ``p`` of body ``b`` with ``r = p - com`` has

    J_p = cdof_lin + cdof_ang x r,    v_p = cvel_lin + w x r,
    Jdot_p qdot = cacc_lin + cacc_ang x r + w x v_p + g   (cacc at qacc = 0 carries -g).

Size: about 690 lines, over the ~600 guideline: every compiled kernel of the controller's robot side
(the model evaluation with its MuJoCo calls, rows, outputs and targets, and the address tables the
tick passes its arrays in) in one module, so that one cache check (:func:`cached_on_disk`) covers
them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import call_p2, call_p2ip, call_p3

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "HEEL",
    "HIP",
    "KIN_SLOTS",
    "LOOP_FIRST",
    "TOE",
    "array_table",
    "bias_accelerations",
    "cache_dir",
    "cached_on_disk",
    "contact_rows",
    "dsp_outputs",
    "dsp_targets",
    "foot_frames",
    "kinematics_update",
    "kinematics_update_table",
    "level_hip",
    "load_state",
    "loop_rows",
    "point_kinematics",
    "ssp_outputs",
    "ssp_targets",
    "tree_arrays",
    "view1",
    "view2",
    "view3",
]

FloatArray = NDArray[np.float64]


def _kernels() -> tuple[Any, ...]:
    return (
        load_state, bias_accelerations, point_kinematics, foot_frames, kinematics_update, loop_rows,
        contact_rows, ssp_outputs, dsp_outputs, level_hip, ssp_targets, dsp_targets,
        kinematics_update_table,
    )  # fmt: skip


def cache_dir() -> str | None:
    """The folder of numba's on-disk cache of these kernels (``__pycache__`` next to this file, or
    under ``NUMBA_CACHE_DIR`` when that is set); None when numba does not say."""
    return numba_cache.cache_dir(point_kinematics)


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds every kernel of this module compiled for this source,
    numba and CPU (None when it cannot tell; :func:`hlip.numba_cache.cached_on_disk`; the fused
    tick's: :func:`hlip.robots.cassie.tick_kernels.cached_on_disk`)."""
    return numba_cache.cached_on_disk(_kernels())


# Point indices (left, right) in the order of kinematics.POINTS, which builds its name maps from them.
TOE = (0, 2)
HEEL = (1, 3)
HIP = (4, 5)
LOOP_FIRST = 6


def tree_arrays(model: Any) -> NDArray[np.int64]:
    """The kinematic tree as one int64 array ``[body_parentid, body_dofadr, body_dofnum]`` (nbody
    each) for :func:`bias_accelerations`."""
    return np.ascontiguousarray(
        np.concatenate((model.body_parentid, model.body_dofadr, model.body_dofnum)), dtype=np.int64
    )


@njit(cache=True, error_model="numpy")
def bias_accelerations(tree, cdof_dot, qvel, gravity, cacc):  # pragma: no cover (compiled)
    """The bodies' spatial accelerations at zero joint acceleration (``cacc``, (nbody, 6), about the
    root subtree's COM, the world's carrying ``-gravity``): ``cacc[b] = cacc[parent] + cdof_dot
    qvel`` over the body's DOFs, MuJoCo's forward pass of ``mj_rnePostConstraint`` with ``qacc =
    0`` without its force passes (the controller reads only ``cacc``; ``cdof_dot`` from
    ``mj_comVel``). ``tree``: :func:`tree_arrays`."""
    nb = cacc.shape[0]
    for c in range(3):
        cacc[0, c] = 0.0
        cacc[0, 3 + c] = -gravity[c]
    for b in range(1, nb):
        p = tree[b]
        adr, n = tree[nb + b], tree[2 * nb + b]
        for c in range(6):
            s = 0.0
            for k in range(n):
                s += cdof_dot[adr + k, c] * qvel[adr + k]
            cacc[b, c] = cacc[p, c] + s


@njit(cache=True, error_model="numpy")
def point_kinematics(xpos, xmat, com, cdof, cvel, cacc, bodies, offsets, mask, g, P, J, V, jdqd):
    """Positions ``P`` (n, 3), Jacobians ``J`` (n, 3, nv), velocities ``V = J qdot`` (n, 3) and
    ``Jdot qdot`` (n, 3) of the points
    ``offsets[k]`` (body frame) of bodies ``bodies[k]``; ``mask[k, i]``: dof i moves point k."""
    n, nv = bodies.shape[0], cdof.shape[0]
    for k in range(n):
        b = bodies[k]
        o0, o1, o2 = offsets[k, 0], offsets[k, 1], offsets[k, 2]
        for c in range(3):
            P[k, c] = xpos[b, c] + xmat[b, 3 * c] * o0 + xmat[b, 3 * c + 1] * o1 + xmat[b, 3 * c + 2] * o2
        r0, r1, r2 = P[k, 0] - com[0], P[k, 1] - com[1], P[k, 2] - com[2]
        for i in range(nv):
            if mask[k, i]:
                a0, a1, a2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
                J[k, 0, i] = cdof[i, 3] + a1 * r2 - a2 * r1
                J[k, 1, i] = cdof[i, 4] + a2 * r0 - a0 * r2
                J[k, 2, i] = cdof[i, 5] + a0 * r1 - a1 * r0
            else:
                J[k, 0, i] = 0.0
                J[k, 1, i] = 0.0
                J[k, 2, i] = 0.0
        w0, w1, w2 = cvel[b, 0], cvel[b, 1], cvel[b, 2]
        v0 = cvel[b, 3] + w1 * r2 - w2 * r1
        v1 = cvel[b, 4] + w2 * r0 - w0 * r2
        v2 = cvel[b, 5] + w0 * r1 - w1 * r0
        V[k, 0], V[k, 1], V[k, 2] = v0, v1, v2
        c0, c1, c2 = cacc[b, 0], cacc[b, 1], cacc[b, 2]
        jdqd[k, 0] = cacc[b, 3] + c1 * r2 - c2 * r1 + w1 * v2 - w2 * v1 + g[0]
        jdqd[k, 1] = cacc[b, 4] + c2 * r0 - c0 * r2 + w2 * v0 - w0 * v2 + g[1]
        jdqd[k, 2] = cacc[b, 5] + c0 * r1 - c1 * r0 + w0 * v1 - w1 * v0 + g[2]


@njit(cache=True, error_model="numpy")
def load_state(qpos, qvel, quat, q_joints, v_lin, omega, qd_joints):
    """The controller's model state from a sensor sample: ``qpos = [0, 0, 0, quat, q_joints]`` (the
    pelvis at the origin), ``qvel = [v_lin (world), omega (pelvis frame), qd_joints]``."""
    for i in range(3):
        qpos[i] = 0.0
        qvel[i] = v_lin[i]
        qvel[3 + i] = omega[i]
    for i in range(4):
        qpos[3 + i] = quat[i]
    for i in range(q_joints.shape[0]):
        qpos[7 + i] = q_joints[i]
    for i in range(qd_joints.shape[0]):
        qvel[6 + i] = qd_joints[i]


@njit(cache=True, error_model="numpy")
def foot_frames(
    xaxis, xanchor, joints, bases, ankle, frc_bias, frc_passive, bias, com, p_com, jac_com, qvel, v_com
):
    """Per foot joint ``joints[k]``: the plantar basis of its axis ``ax = xaxis[joints[k]]`` (close
    to world y) into ``bases[k]``, two unit rows normal to it, ``e1 = ax x e_x / |.| = (0, az, -ay) /
    n`` and ``e2 = ax x e1``, and its anchor ``xanchor[joints[k]]`` into ``ankle[k]``;
    and the state's other per-tick vectors: ``bias = frc_bias - frc_passive``, ``p_com = com``,
    ``v_com = jac_com qvel``."""
    for k in range(joints.shape[0]):
        j = joints[k]
        x, y, z = xaxis[j, 0], xaxis[j, 1], xaxis[j, 2]
        n2 = y * y + z * z
        r = 1.0 / math.sqrt(n2)
        bases[k, 0, 0] = 0.0
        bases[k, 0, 1] = z * r
        bases[k, 0, 2] = -y * r
        bases[k, 1, 0] = -n2 * r
        bases[k, 1, 1] = x * y * r
        bases[k, 1, 2] = x * z * r
        for c in range(3):
            ankle[k, c] = xanchor[j, c]
    for i in range(bias.shape[0]):
        bias[i] = frc_bias[i] - frc_passive[i]
    for c in range(3):
        p_com[c] = com[c]
        s = 0.0
        for i in range(qvel.shape[0]):
            s += jac_com[c, i] * qvel[i]
        v_com[c] = s


@njit(cache=True, error_model="numpy")
def com_momentum(M, mass, qvel, rot, origin, com, jac_com, angmom):
    """The root subtree's COM Jacobian and, when ``angmom`` has 3 entries, its angular momentum about
    the COM (world frame), from the mass matrix ``M``: with the root's free joint at dofs 0-5 (linear
    velocity in the world frame, angular in the body's), the generalized momentum of its dofs is the
    robot's momentum, ``M[0:3] qdot = m v_com`` (so ``jac_com = M[0:3] / m``, what
    ``mj_jacSubtreeCom`` sums body by body) and ``M[3:6] qdot`` the angular momentum about the root's
    origin ``origin`` in its frame ``rot`` (so ``L_com = rot M[3:6] qdot - (com - origin) x m v_com``,
    what ``mj_subtreeVel`` sums body by body); the same to rounding (1e-15,
    tests/test_cassie_kernels.py). ``v_com = jac_com qvel`` is summed as :func:`foot_frames` does."""
    nv = M.shape[1]
    for c in range(3):
        for i in range(nv):
            jac_com[c, i] = M[c, i] / mass
    if angmom.shape[0] != 3:
        return
    lx = ly = lz = 0.0
    vx = vy = vz = 0.0  # v_com = jac_com qvel (foot_frames' sum, in its order)
    for i in range(nv):
        q = qvel[i]
        lx += M[3, i] * q
        ly += M[4, i] * q
        lz += M[5, i] * q
    for c in range(3):
        s = 0.0
        for i in range(nv):
            s += jac_com[c, i] * qvel[i]
        if c == 0:
            vx = s
        elif c == 1:
            vy = s
        else:
            vz = s
    rx, ry, rz = com[0] - origin[0], com[1] - origin[1], com[2] - origin[2]
    px, py, pz = mass * vx, mass * vy, mass * vz
    angmom[0] = rot[0, 0] * lx + rot[0, 1] * ly + rot[0, 2] * lz - (ry * pz - rz * py)
    angmom[1] = rot[1, 0] * lx + rot[1, 1] * ly + rot[1, 2] * lz - (rz * px - rx * pz)
    angmom[2] = rot[2, 0] * lx + rot[2, 1] * ly + rot[2, 2] * lz - (rx * py - ry * px)


# the MuJoCo functions kinematics_update calls, in the order of its address array (kinematics.py)
# (the stages of mj_fwdPosition / mj_fwdVelocity the controller reads, without the cameras and
# lights, tendons, flexes, collision, constraints and actuator transmission / velocity, and
# mj_rnePostConstraint's acceleration pass as bias_accelerations: the same state bit for bit on the
# controller's model, which has no tendons or flexes and has contacts and constraints disabled;
# tests/test_cassie_kernels.py)
MJ_FUNCTIONS = (
    "mj_kinematics", "mj_comPos", "mj_makeM", "mj_factorM", "mj_comVel", "mj_passive", "mj_rne",
    "mj_fullM",
)  # fmt: skip


@njit(cache=True, error_model="numpy")
def kinematics_update(
    fn, m, d, qpos, qvel, quat, q_joints, v_lin, omega, qd_joints, qacc, M, jac_com, mass,
    angmom_out, xpos, xmat, com, cdof, cvel, cacc, bodies, offsets, mask, g, P, J, V, jdqd,
    xaxis, xanchor, joints, bases, ankle, frc_bias, frc_passive, bias, p_com, v_com, tree, cdof_dot,
):  # fmt: skip
    """The controller's whole model evaluation of one tick in one compiled call: :func:`load_state`,
    MuJoCo's position stages ``mj_kinematics``, ``mj_comPos``, ``mj_makeM``, ``mj_factorM``, its
    velocity stages ``mj_comVel``, ``mj_passive``, ``mj_rne`` (into ``qfrc_bias``: ``frc_bias``),
    ``mj_fullM`` (into ``M``), ``qacc = 0``, the bodies' accelerations at it
    (:func:`bias_accelerations`, ``mj_rnePostConstraint``'s ``cacc``; ``tree``:
    :func:`tree_arrays`), :func:`com_momentum` (the COM Jacobian into ``jac_com`` and, when
    ``angmom_out`` has 3 entries, the angular momentum about the COM into it, from ``M`` and the
    total mass ``mass`` [kg]), then :func:`point_kinematics` and :func:`foot_frames`: the same C
    functions and kernels in the same order
    as the Python path (kinematics.CassieKinematics._evaluate_python), called by address (``fn``,
    the addresses of :data:`MJ_FUNCTIONS`; ``m``, ``d``: the MjModel / MjData addresses) through
    :mod:`hlip.numba_ccall`. The MjData arrays passed are views of ``d``'s own buffers."""
    load_state(qpos, qvel, quat, q_joints, v_lin, omega, qd_joints)
    for k in range(4):  # kinematics, comPos, makeM, factorM
        call_p2(fn[k], m, d)
    call_p2(fn[4], m, d)  # comVel
    call_p2(fn[5], m, d)  # passive
    call_p2ip(fn[6], m, d, 0, frc_bias.ctypes.data)  # rne without acceleration: the bias forces
    call_p3(fn[7], m, d, M.ctypes.data)
    for i in range(qacc.shape[0]):
        qacc[i] = 0.0
    bias_accelerations(tree, cdof_dot, qvel, g, cacc)
    com_momentum(M, mass, qvel, xmat[1].reshape((3, 3)), xpos[1], com, jac_com, angmom_out)
    point_kinematics(xpos, xmat, com, cdof, cvel, cacc, bodies, offsets, mask, g, P, J, V, jdqd)
    foot_frames(xaxis, xanchor, joints, bases, ankle, frc_bias, frc_passive, bias, com, p_com, jac_com,
                qvel, v_com)  # fmt: skip


# ------------------------------------------------------------------ arrays by address
# A compiled call's array arguments cost numba ~0.05 us each (type check, unboxing): the tick's
# kernels take the arrays the controller owns for its whole life as one table of addresses.


def array_table(arrays: Sequence[NDArray[np.float64]]) -> NDArray[np.int64]:
    """The table (len(arrays), 4) of the arrays' data addresses and up to three dimensions, after
    checking that each is float64 and C-contiguous (the kernels read them as such). The caller keeps
    the arrays alive as long as the table is used."""
    tab = np.zeros((len(arrays), 4), dtype=np.int64)
    for k, a in enumerate(arrays):
        if a.dtype != np.float64 or not a.flags.c_contiguous or not 1 <= a.ndim <= 3:
            raise TypeError(f"table entry {k}: a C-contiguous float64 array of 1-3 dimensions needed")
        tab[k, 0] = a.ctypes.data
        tab[k, 1 : 1 + a.ndim] = a.shape
    return tab


@intrinsic
def _f64_pointer(typingctx: Any, address: Any) -> Any:
    """The integer ``address`` as a ``double*``."""
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.inttoptr(args[0], ir.PointerType(ir.DoubleType()))

    return sig, codegen


@njit(cache=True, error_model="numpy")
def view1(tab, k):  # pragma: no cover (compiled)
    """Entry ``k`` of an :func:`array_table` as a 1-D array (its memory, not a copy); view2 and
    view3 for 2-D and 3-D entries."""
    return carray(_f64_pointer(tab[k, 0]), (tab[k, 1],))  # type: ignore[call-arg]


@njit(cache=True, error_model="numpy")
def view2(tab, k):  # pragma: no cover (compiled)
    return carray(_f64_pointer(tab[k, 0]), (tab[k, 1], tab[k, 2]))  # type: ignore[call-arg]


@njit(cache=True, error_model="numpy")
def view3(tab, k):  # pragma: no cover (compiled)
    return carray(_f64_pointer(tab[k, 0]), (tab[k, 1], tab[k, 2], tab[k, 3]))  # type: ignore[call-arg]


# kinematics_update_table's arrays, in table order (named as kinematics_update's arguments)
KIN_SLOTS = (
    "qpos", "qvel", "qacc", "M", "jac_com", "angmom_out", "xpos", "xmat", "com", "cdof",
    "cvel", "cacc", "offsets", "g", "P", "J", "V", "jdqd", "xaxis", "xanchor", "bases", "ankle",
    "frc_bias", "frc_passive", "bias", "p_com", "v_com", "cdof_dot",
)  # fmt: skip


@njit(cache=True, error_model="numpy")
def kinematics_update_table(
    fn, m, d, t, mass, quat, q_joints, v_lin, omega, qd_joints, bodies, mask, joints, tree
):  # fmt: skip  # pragma: no cover (compiled)
    """:func:`kinematics_update` with its float arrays from the table ``t`` (:data:`KIN_SLOTS`
    order, :func:`array_table`); the total mass, the sensor sample's arrays and the index arrays as
    arguments."""
    kinematics_update(
        fn, m, d, view1(t, 0), view1(t, 1), quat, q_joints, v_lin, omega, qd_joints, view1(t, 2),
        view2(t, 3), view2(t, 4), mass, view1(t, 5), view2(t, 6), view2(t, 7), view1(t, 8),
        view2(t, 9), view2(t, 10), view2(t, 11), bodies, view2(t, 12), mask, view1(t, 13),
        view2(t, 14), view3(t, 15), view2(t, 16), view2(t, 17), view2(t, 18), view2(t, 19), joints,
        view3(t, 20), view2(t, 21), view1(t, 22), view1(t, 23), view1(t, 24), view1(t, 25),
        view1(t, 26), tree, view2(t, 27),
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def loop_rows(J, jdqd, bases, out_J, out_jd):
    """The 10 independent loop-closure rows (per side: plantar loop along ``bases[side]`` (2), achilles
    loop x, y, z (3)), anchor 1 minus anchor 2; loop k's anchors are points 6 + 2k and 7 + 2k with
    loops ordered (left plantar, left achilles, right plantar, right achilles)."""
    nv = J.shape[2]
    for side in range(2):
        p1, p2 = LOOP_FIRST + 4 * side, LOOP_FIRST + 4 * side + 1
        a1, a2 = p1 + 2, p2 + 2
        for r in range(2):
            e0, e1, e2 = bases[side, r, 0], bases[side, r, 1], bases[side, r, 2]
            row = 5 * side + r
            for i in range(nv):
                out_J[row, i] = (
                    e0 * (J[p1, 0, i] - J[p2, 0, i])
                    + e1 * (J[p1, 1, i] - J[p2, 1, i])
                    + e2 * (J[p1, 2, i] - J[p2, 2, i])
                )
            out_jd[row] = (
                e0 * (jdqd[p1, 0] - jdqd[p2, 0])
                + e1 * (jdqd[p1, 1] - jdqd[p2, 1])
                + e2 * (jdqd[p1, 2] - jdqd[p2, 2])
            )
        for c in range(3):
            row = 5 * side + 2 + c
            for i in range(nv):
                out_J[row, i] = J[a1, c, i] - J[a2, c, i]
            out_jd[row] = jdqd[a1, c] - jdqd[a2, c]


@njit(cache=True, error_model="numpy")
def contact_rows(P, J, jdqd, feet, out_J, out_jd):
    """Stance rows of the feet ``feet`` (0 left, 1 right): per foot the toe's x, y, z rows and the
    heel's z and lateral rows (lateral: horizontal normal of the heel -> toe axis)."""
    nv = J.shape[2]
    for k in range(feet.shape[0]):
        it, ih = TOE[feet[k]], HEEL[feet[k]]
        ax, ay = P[it, 0] - P[ih, 0], P[it, 1] - P[ih, 1]
        n = math.sqrt(ax * ax + ay * ay)
        nx, ny = -ay / n, ax / n
        o = 5 * k
        for c in range(3):
            for i in range(nv):
                out_J[o + c, i] = J[it, c, i]
            out_jd[o + c] = jdqd[it, c]
        for i in range(nv):
            out_J[o + 3, i] = J[ih, 2, i]
            out_J[o + 4, i] = nx * J[ih, 0, i] + ny * J[ih, 1, i]
        out_jd[o + 3] = jdqd[ih, 2]
        out_jd[o + 4] = nx * jdqd[ih, 0] + ny * jdqd[ih, 1]


# ------------------------------------------------------------------ outputs
@njit(cache=True, error_model="numpy")
def _combo(P, J, jdqd, qvel, i_plus, w_plus, i_minus, w_minus, n_minus, d, DJ, dv, da):
    """``d = sum w+ p[i+] - sum w- p[i-]`` with its Jacobian rows (3, nv), velocity and bias; the
    indices and weights are tuples (no array allocated per call), the first ``n_minus`` of
    ``i_minus`` used."""
    nv = J.shape[2]
    for c in range(3):
        d[c] = 0.0
        da[c] = 0.0
        for i in range(nv):
            DJ[c, i] = 0.0
        for t in range(len(i_plus)):
            p, w = i_plus[t], w_plus[t]
            d[c] += w * P[p, c]
            da[c] += w * jdqd[p, c]
            for i in range(nv):
                DJ[c, i] += w * J[p, c, i]
        for t in range(n_minus):
            p, w = i_minus[t], w_minus[t]
            d[c] -= w * P[p, c]
            da[c] -= w * jdqd[p, c]
            for i in range(nv):
                DJ[c, i] -= w * J[p, c, i]
        s = 0.0
        for i in range(nv):
            s += DJ[c, i] * qvel[i]
        dv[c] = s


@njit(cache=True, error_model="numpy")
def _length_row(d, DJ, v, a, row, jac):
    """|d| into ``jac[row]`` (its gradient row); returns (length, Jdot qdot)."""
    L = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    u0, u1, u2 = d[0] / L, d[1] / L, d[2] / L
    for i in range(DJ.shape[1]):
        jac[row, i] = u0 * DJ[0, i] + u1 * DJ[1, i] + u2 * DJ[2, i]
    ud = u0 * v[0] + u1 * v[1] + u2 * v[2]
    vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    return L, u0 * a[0] + u1 * a[1] + u2 * a[2] + (vv - ud * ud) / L


@njit(cache=True, error_model="numpy")
def _foot_grad(ax, ay, az):
    """Gradient rows of (pitch, yaw) = (atan2(-az, rho), atan2(ay, ax)) of the axis (ax, ay, az)."""
    rho2 = ax * ax + ay * ay
    rho = math.sqrt(rho2)
    n2 = rho2 + az * az
    return az * ax / (rho * n2), az * ay / (rho * n2), -rho / n2, -ay / rho2, ax / rho2


@njit(cache=True, error_model="numpy")
def _euler_rows(R, qvel, row, jac, y, bias):
    """Pelvis roll, pitch, yaw (ZYX) of ``R`` (3, 3) into ``y[row:row+3]``, their rows on the
    body-frame angular velocity (``qvel[3:6]``) and ``Jdot qdot`` (``-E^-1 Edot`` rates)."""
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    roll = math.atan2(r21, r22)
    pitch = math.asin(max(-1.0, min(1.0, -r20)))
    yaw = math.atan2(r10, r00)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    a0, a1 = cy / cp, sy / cp
    c0, c1 = sp * a0, sp * a1
    for k in range(3):
        for i in range(jac.shape[1]):
            jac[row + k, i] = 0.0
    E = jac[row : row + 3, 3:6]  # E's entries are the rows' angular-velocity columns (no allocation)
    E[0, 0], E[0, 1], E[0, 2] = a0 * r00 + a1 * r10, a0 * r01 + a1 * r11, a0 * r02 + a1 * r12
    E[1, 0], E[1, 1], E[1, 2] = -sy * r00 + cy * r10, -sy * r01 + cy * r11, -sy * r02 + cy * r12
    E[2, 0] = c0 * r00 + c1 * r10 + r20
    E[2, 1] = c0 * r01 + c1 * r11 + r21
    E[2, 2] = c0 * r02 + c1 * r12 + r22
    w0, w1, w2 = qvel[3], qvel[4], qvel[5]
    rd = E[0, 0] * w0 + E[0, 1] * w1 + E[0, 2] * w2
    pd = E[1, 0] * w0 + E[1, 1] * w1 + E[1, 2] * w2
    yd = E[2, 0] * w0 + E[2, 1] * w1 + E[2, 2] * w2
    v0 = (-sy * cp * yd - cy * sp * pd) * rd - cy * yd * pd
    v1 = (cy * cp * yd - sy * sp * pd) * rd - sy * yd * pd
    v2 = -cp * pd * rd
    y[row], y[row + 1], y[row + 2] = roll, pitch, yaw
    bias[row] = -(a0 * v0 + a1 * v1)
    bias[row + 1] = -(-sy * v0 + cy * v1)
    bias[row + 2] = -(c0 * v0 + c1 * v1 + v2)


@njit(cache=True, error_model="numpy")
def ssp_outputs(P, J, jdqd, R, qvel, stance, y, jac, bias):
    """SSP outputs (9): stance and swing leg length (hip-pitch joint to foot centre), pelvis roll,
    pitch, yaw, swing foot pitch and yaw (heel -> toe axis), step length and width (swing toe minus
    stance toe, world x and y); values ``y``, Jacobian ``jac`` (9, nv), ``Jdot qdot`` ``bias``."""
    nv = J.shape[2]
    sw = 1 - stance
    scratch = np.empty(3 * nv + 9)  # DJ (3, nv) and d, dv, da: one allocation
    DJ = scratch[: 3 * nv].reshape((3, nv))
    d, dv, da = scratch[3 * nv : 3 * nv + 3], scratch[3 * nv + 3 : 3 * nv + 6], scratch[3 * nv + 6 :]
    half = (0.5, 0.5)
    one = (1.0,)
    # legs: foot centre - hip
    for k, side in ((0, stance), (1, sw)):
        ip = (TOE[side], HEEL[side])
        im = (HIP[side],)
        _combo(P, J, jdqd, qvel, ip, half, im, one, 1, d, DJ, dv, da)
        y[k], bias[k] = _length_row(d, DJ, dv, da, k, jac)
    _euler_rows(R, qvel, 2, jac, y, bias)
    # swing foot axis: toe - heel
    _combo(P, J, jdqd, qvel, (TOE[sw],), one, (HEEL[sw],), one, 1, d, DJ, dv, da)
    ax, ay, az = d[0], d[1], d[2]
    g = _foot_grad(ax, ay, az)
    y[5] = math.atan2(-az, math.sqrt(ax * ax + ay * ay))
    y[6] = math.atan2(ay, ax)
    b5 = g[0] * da[0] + g[1] * da[1] + g[2] * da[2]
    b6 = g[3] * da[0] + g[4] * da[1]
    nrm = math.sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2])
    if nrm > 1e-12:
        # dG/dt adot by a central difference of the gradient along the axis velocity
        h = 1e-5 / nrm
        p = _foot_grad(ax + h * dv[0], ay + h * dv[1], az + h * dv[2])
        m = _foot_grad(ax - h * dv[0], ay - h * dv[1], az - h * dv[2])
        kk = 1.0 / (2.0 * h)
        b5 += ((p[0] - m[0]) * dv[0] + (p[1] - m[1]) * dv[1] + (p[2] - m[2]) * dv[2]) * kk
        b6 += ((p[3] - m[3]) * dv[0] + (p[4] - m[4]) * dv[1]) * kk
    bias[5], bias[6] = b5, b6
    for i in range(nv):
        jac[5, i] = g[0] * DJ[0, i] + g[1] * DJ[1, i] + g[2] * DJ[2, i]
        jac[6, i] = g[3] * DJ[0, i] + g[4] * DJ[1, i]
    # step: swing toe - stance toe
    _combo(P, J, jdqd, qvel, (TOE[sw],), one, (TOE[stance],), one, 1, d, DJ, dv, da)
    for c in range(2):
        y[7 + c] = d[c]
        bias[7 + c] = da[c]
        for i in range(nv):
            jac[7 + c, i] = DJ[c, i]


@njit(cache=True, error_model="numpy")
def dsp_outputs(P, J, jdqd, R, qvel, pelvis_xy, standing, y, jac, bias):
    """DSP outputs: left and right leg length, pelvis roll, pitch, yaw and, when ``standing``, the
    pelvis x, y over the mean of the four foot points (7 rows, else 5)."""
    nv = J.shape[2]
    scratch = np.empty(3 * nv + 9)  # DJ (3, nv) and d, dv, da: one allocation
    DJ = scratch[: 3 * nv].reshape((3, nv))
    d, dv, da = scratch[3 * nv : 3 * nv + 3], scratch[3 * nv + 3 : 3 * nv + 6], scratch[3 * nv + 6 :]
    half = (0.5, 0.5)
    one = (1.0,)
    for side in range(2):
        ip = (TOE[side], HEEL[side])
        _combo(P, J, jdqd, qvel, ip, half, (HIP[side],), one, 1, d, DJ, dv, da)
        y[side], bias[side] = _length_row(d, DJ, dv, da, side, jac)
    _euler_rows(R, qvel, 2, jac, y, bias)
    if standing:
        feet = (TOE[0], HEEL[0], TOE[1], HEEL[1])
        _combo(P, J, jdqd, qvel, feet, (0.25, 0.25, 0.25, 0.25), (0,), one, 0, d, DJ, dv, da)
        for c in range(2):
            y[5 + c] = pelvis_xy[c] - d[c]
            bias[5 + c] = -da[c]
            for i in range(nv):
                jac[5 + c, i] = -DJ[c, i]
            jac[5 + c, c] += 1.0  # qvel[0:3] is the pelvis linear velocity in the world frame


# ---------------------------------------------------------------- SSP targets (planner/trajectories.py)
#
# The same arithmetic as hlip.planner.trajectories (smooth_blend, leg_length_targets,
# swing_height_target) and CassieController's swing-length-from-height and step blend, on floats in one
# compiled call per tick; tests/test_cassie_kernels.py checks them against those Python functions.

# indices of the gait constants in ssp_targets' ``par`` (CassieController builds it once)
PAR_T_SSP, PAR_L0, PAR_PUSH_OFF, PAR_TD_EXT, PAR_LATE_EXT, PAR_RETRACTION = 0, 1, 2, 3, 4, 5
PAR_Z_END, PAR_LATE_DESCENT, PAR_APEX, PAR_BLEND_S, PAR_FOOT_HEIGHT, PAR_LIFTOFF, N_PAR = (
    6,
    7,
    8,
    9,
    10,
    11,
    12,
)


@njit(cache=True, error_model="numpy")
def smooth_blend(s, duration):
    """:func:`hlip.planner.trajectories.smooth_blend` (quintic smoothstep c, dc/ds, d2c/ds2)."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= duration:
        return 1.0, 0.0, 0.0
    x = s / duration
    c = math.pow(x, 3.0) * (10 - 15 * x + 6 * x * x)
    dc = 30 * x * x * math.pow(1 - x, 2.0) / duration
    ddc = 60 * x * (1 - x) * (1 - 2 * x) / math.pow(duration, 2.0)
    return c, dc, ddc


@njit(cache=True, error_model="numpy")
def level_hip(P, V, p_ankle, leg, dxdd, Lp, Lpd, Lpdd):
    """:func:`hlip.planner.level_hip_length` on the points (the same arithmetic in the same order;
    tests/test_cassie_targets_kernel.py compares the two bit for bit): the length ``(L, Ldot,
    Lddot)`` [m, m/s, m/s^2] of leg ``leg`` (0 left, 1 right) that keeps the hip at the height the
    profile ``(Lp, Lpd, Lpdd)`` gives with the hip over the ankle, ``L = sqrt(Lp^2 + dx^2 - c^2)``:
    ``dx`` the hip-pitch point minus the foot centre in x (``P``, velocities ``V``), ``c`` the ankle
    ``p_ankle[leg]`` minus the foot centre, ``dxdd`` [m/s^2] the second derivative of ``dx`` (the
    H-LIP's, from the caller)."""
    ih, it, ie = HIP[leg], TOE[leg], HEEL[leg]
    fc = 0.5 * (P[it, 0] + P[ie, 0])
    dx = P[ih, 0] - fc
    dxd = V[ih, 0] - 0.5 * (V[it, 0] + V[ie, 0])
    c = p_ankle[leg, 0] - fc
    L = math.sqrt(Lp * Lp + dx * dx - c * c)
    Ld = (Lp * Lpd + dx * dxd) / L
    Ldd = (Lp * Lpdd + Lpd * Lpd + dx * dxdd + dxd * dxd - Ld * Ld) / L
    return L, Ld, Ldd


@njit(cache=True, error_model="numpy")
def _errors(y, jac, qvel, yd, ydd, e, edot):
    """``e = y - yd``, ``edot = jac qvel - ydd``."""
    nv = qvel.shape[0]
    for i in range(yd.shape[0]):
        e[i] = y[i] - yd[i]
        s = 0.0
        for j in range(nv):
            s += jac[i, j] * qvel[j]
        edot[i] = s - ydd[i]


@njit(cache=True, error_model="numpy")
def ssp_targets(
    par, ts, swing_start_m, swing_z0_m, profile, Lp, Lpd, Lpdd, plan, rate, plan_ts, step0,
    P, V, stance, y, jac, qvel, yd, ydd, yddd, e, edot, ld, level, p_ankle, p_com, lam2,
):  # fmt: skip
    """Desired SSP outputs at ``ts`` [s] into SSP and their errors, in :func:`ssp_outputs`' row
    order: yd, ydd, yddd (9 each: stance and swing leg length, zeros for the pelvis and swing foot
    angles, step length and width), ``e = y - yd``, ``edot = jac qvel - ydd`` and the planned step
    ``ld = plan + rate (ts - plan_ts)`` (2).

    Stance leg: ``(Lp, Lpd, Lpdd)`` when ``profile`` (the aSLIP leg profile, evaluated by the
    caller), else leg_length_targets' push-off profile. Swing leg: with ``par[PAR_FOOT_HEIGHT]`` the
    length that puts the foot centre at swing_height_target's height above the stance foot (from
    the points ``P`` and velocities ``V``), else leg_length_targets' swing profile. Step: the seed's
    blend ``(1 - c) step0 + c ld`` with ``c`` the quintic over ``par[PAR_BLEND_S]``. With
    ``level`` (``leg_target="height"``) the stance leg's value is then taken through
    :func:`level_hip` with the H-LIP's ``dxdd = lam2 (p_com - p_ankle[stance])`` in x (seed Eq. 1;
    ``lam2`` = lambda^2 [1/s^2])."""
    T = par[PAR_T_SSP]
    L0 = par[PAR_L0]
    sw = 1 - stance
    # ---- stance leg (leg_length_targets: push-off over the last 30 % of SSP)
    if profile:
        Ls, Lsd, Lsdd = Lp, Lpd, Lpdd
    else:
        po = par[PAR_PUSH_OFF]
        c, dc, ddc = smooth_blend(ts - 0.7 * T, 0.3 * T)
        Ls, Lsd, Lsdd = L0 + po * c, po * dc, po * ddc
    if level:
        dxdd = lam2 * (p_com[0] - p_ankle[stance, 0])
        Ls, Lsd, Lsdd = level_hip(P, V, p_ankle, stance, dxdd, Ls, Lsd, Lsdd)
    # ---- swing leg
    if par[PAR_FOOT_HEIGHT] != 0.0:
        # swing_height_target: height of the foot centre above the stance foot
        z_end = par[PAR_Z_END]
        vdesc = par[PAR_LATE_DESCENT]
        if ts >= T:
            z, dz, ddz = z_end - vdesc * (ts - T), -vdesc, 0.0
        else:
            c, dc, ddc = smooth_blend(ts, T)
            w = math.pi / T
            h = par[PAR_APEX]
            sn, cs = math.sin(w * ts), math.cos(w * ts)
            b, db, ddb = sn * sn, 2 * w * sn * cs, 2 * w * w * (cs * cs - sn * sn)
            if par[PAR_LIFTOFF] != 0.0 and ts < 0.5 * T:  # swing_liftoff="smooth" (swing_bump)
                q = math.pi * math.pi / 4.0
                a3, a4, a5 = 10.0 - q, -15.0 + 2.0 * q, 6.0 - q
                u = 2.0 * ts / T
                k = 2.0 / T
                b = u * u * u * (a3 + u * (a4 + u * a5))
                db = k * u * u * (3 * a3 + u * (4 * a4 + u * 5 * a5))
                ddb = k * k * u * (6 * a3 + u * (12 * a4 + u * 20 * a5))
            v = -vdesc
            t = ts
            g = v * (t - T) * math.pow(t, 3.0) / math.pow(T, 3.0)
            dg = v * (math.pow(t, 3.0) + 3 * (t - T) * math.pow(t, 2.0)) / math.pow(T, 3.0)
            ddg = v * (6 * math.pow(t, 2.0) + 6 * (t - T) * t) / math.pow(T, 3.0)
            z = (1 - c) * swing_z0_m + c * z_end + h * b + g
            dz = dc * (z_end - swing_z0_m) + h * db + dg
            ddz = ddc * (z_end - swing_z0_m) + h * ddb + ddg
        # the swing leg length that puts the foot there (CassieController._swing_length_from_height)
        it, ih, ip = TOE[sw], HEEL[sw], HIP[sw]
        z_st = 0.5 * (P[TOE[stance], 2] + P[HEEL[stance], 2])
        vz = V[ip, 2] - 0.5 * (V[TOE[stance], 2] + V[HEEL[stance], 2])
        dx, dy = 0.5 * (P[it, 0] + P[ih, 0]) - P[ip, 0], 0.5 * (P[it, 1] + P[ih, 1]) - P[ip, 1]
        vx, vy = 0.5 * (V[it, 0] + V[ih, 0]) - V[ip, 0], 0.5 * (V[it, 1] + V[ih, 1]) - V[ip, 1]
        dv = P[ip, 2] - z_st - z
        Lw = math.sqrt(dx * dx + dy * dy + dv * dv)
        Lwd = (dx * vx + dy * vy + dv * (vz - dz)) / Lw
        Lwdd = -dv * ddz / Lw
    else:
        L_end = L0 + par[PAR_TD_EXT]
        if ts >= T:
            late = ts - T
            Lw, Lwd, Lwdd = L_end + par[PAR_LATE_EXT] * late, par[PAR_LATE_EXT], 0.0
        else:
            c, dc, ddc = smooth_blend(ts, T)
            base = (1 - c) * swing_start_m + c * L_end
            dbase = dc * (L_end - swing_start_m)
            ddbase = ddc * (L_end - swing_start_m)
            w = math.pi / T
            h = par[PAR_RETRACTION]
            sn, cs = math.sin(w * ts), math.cos(w * ts)
            Lw = base - h * sn * sn
            Lwd = dbase - 2 * h * w * sn * cs
            Lwdd = ddbase - 2 * h * w * w * (cs * cs - sn * sn)
    # ---- step: blend from the lift-off step to the plan moving on at its rate
    c, dc, ddc = smooth_blend(ts, par[PAR_BLEND_S])
    for i in range(yd.shape[0]):
        yd[i] = 0.0
        ydd[i] = 0.0
        yddd[i] = 0.0
    yd[0], ydd[0], yddd[0] = Ls, Lsd, Lsdd
    yd[1], ydd[1], yddd[1] = Lw, Lwd, Lwdd
    for k in range(2):
        lk = plan[k] + rate[k] * (ts - plan_ts)
        ld[k] = lk
        yd[7 + k] = (1 - c) * step0[k] + c * lk
        ydd[7 + k] = dc * (lk - step0[k]) + c * rate[k]
        yddd[7 + k] = ddc * (lk - step0[k]) + 2 * dc * rate[k]
    _errors(y, jac, qvel, yd, ydd, e, edot)


@njit(cache=True, error_model="numpy")
def dsp_targets(
    standing, t, blend_s, L0, L_left0, L_right0, p_com, sway_on, a2, a3, tau,
    profile, i_trail, trail, lead, y, jac, qvel, yd, ydd, yddd, e, edot, level, P, V, p_ankle,
):  # fmt: skip
    """Desired outputs of standing and of the walking DSP in :func:`dsp_outputs`' row order (7,
    standing set: legs, pelvis angles, pelvis x, y over the feet) and their errors ``e``, ``edot``
    (CassieController's standing and DSP targets, on floats).

    Standing: leg lengths blended from their first values ``L_left0``, ``L_right0`` to ``L0`` by
    the quintic over ``blend_s``; the pelvis over the feet at minus the COM offset ``p_com`` plus,
    with ``sway_on``, the cubic sway ``a2 tau^2 + a3 tau^3`` in y. Walking DSP: both legs at ``L0``
    or, with ``profile``, the trailing leg (index ``i_trail``) at ``trail`` and the other at
    ``lead`` (each (L, Ldot, Lddot)); the pelvis rows with zero error and zero desired acceleration
    (their desired velocity is the measured one); with ``level`` (``leg_target="height"``) both
    legs' values are then taken through :func:`level_hip` with ``dxdd = 0`` (the H-LIP's DSP:
    constant velocity, seed Eq. 2)."""
    for i in range(7):
        yd[i] = 0.0
        ydd[i] = 0.0
        yddd[i] = 0.0
    nv = qvel.shape[0]
    if standing:
        c, dc, ddc = smooth_blend(t, blend_s)
        yd[0] = (1 - c) * L_left0 + c * L0
        yd[1] = (1 - c) * L_right0 + c * L0
        ydd[0] = dc * (L0 - L_left0)
        ydd[1] = dc * (L0 - L_right0)
        yddd[0] = ddc * (L0 - L_left0)
        yddd[1] = ddc * (L0 - L_right0)
        p = v = a = 0.0
        if sway_on:
            p = a2 * math.pow(tau, 2.0) + a3 * math.pow(tau, 3.0)
            v = 2 * a2 * tau + 3 * a3 * math.pow(tau, 2.0)
            a = 2 * a2 + 6 * a3 * tau
        yd[5] = -p_com[0] + 0.0
        yd[6] = -p_com[1] + p
        ydd[6], yddd[6] = v, a
    else:
        yd[0] = yd[1] = L0
        if profile:
            i_lead = 1 - i_trail
            yd[i_trail], ydd[i_trail], yddd[i_trail] = trail[0], trail[1], trail[2]
            yd[i_lead], ydd[i_lead], yddd[i_lead] = lead[0], lead[1], lead[2]
        if level:
            for i in range(2):
                yd[i], ydd[i], yddd[i] = level_hip(P, V, p_ankle, i, 0.0, yd[i], ydd[i], yddd[i])
        yd[5], yd[6] = y[5], y[6]
        for i in range(5, 7):
            s = 0.0
            for j in range(nv):
                s += jac[i, j] * qvel[j]
            ydd[i] = s
    _errors(y, jac, qvel, yd, ydd, e, edot)
