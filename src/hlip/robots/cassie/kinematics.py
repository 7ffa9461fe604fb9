"""The controller's own model evaluation: one ``mj_forward`` per tick on a private ``MjData``.

:class:`CassieKinematics` turns an :class:`~hlip.robots.observation.Observation` into a full model
state in a pelvis-centred frame (the pelvis origin is put at the world origin: the controller never
uses the absolute position, which the robot does not sense), evaluates the mass matrix, the bias
forces and the point Jacobians it needs (toe and heel of each foot, the hip-pitch joints, the loop
anchors), their velocities and ``Jdot * qdot`` terms, from MuJoCo's motion subspaces ``cdof`` and
the bodies' ``cvel`` / ``cacc`` at zero joint acceleration
(:func:`hlip.robots.cassie.kernels.point_kinematics`;
tests/test_cassie_kernels.py checks them against ``mj_jac`` / ``mj_jacDot``).

The controller's copy of the model has contacts and constraints disabled (they would only cost time:
the controller builds its own contact and loop-closure rows); the simulated model is untouched.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.robots import mujoco_native
from hlip.robots.cassie import kernels
from hlip.robots.cassie import spec as cst
from hlip.robots.observation import Observation
from hlip.wbc import kernels as wbc_kernels
from hlip.wbc.tasks import OutputRows

__all__ = [
    "I_HEEL",
    "I_HIP",
    "I_LOOP_FIRST",
    "I_TOE",
    "N_LOOP_ROWS",
    "POINTS",
    "CassieKinematics",
    "KinematicState",
    "spring_dofs",
]

FloatArray = NDArray[np.float64]

# Named points, in the order of KinematicState.p_points_m / jac_points.
POINTS: tuple[str, ...] = (
    "left-toe",
    "left-heel",
    "right-toe",
    "right-heel",
    "left-hip",
    "right-hip",
    "left-loop-plantar-1",
    "left-loop-plantar-2",
    "left-loop-achilles-1",
    "left-loop-achilles-2",
    "right-loop-plantar-1",
    "right-loop-plantar-2",
    "right-loop-achilles-1",
    "right-loop-achilles-2",
)
# the compiled kernels index the points by these (kernels.TOE etc.): one source for both
I_TOE = dict(zip(cst.SIDES, kernels.TOE, strict=True))
I_HEEL = dict(zip(cst.SIDES, kernels.HEEL, strict=True))
I_HIP = dict(zip(cst.SIDES, kernels.HIP, strict=True))
I_LOOP_FIRST = kernels.LOOP_FIRST
# independent loop-closure rows: per side the plantar loop (2 rows) and the achilles loop (3)
N_LOOP_ROWS = 2 * (2 + 3)


def spring_dofs(model: mujoco.MjModel) -> NDArray[np.int64]:
    """DOF indices of the four springs (left shin, left heel spring, right shin, right heel spring)."""
    return np.array(
        [model.jnt_dofadr[model.joint(cst.joint(s, j)).id] for s in cst.SIDES for j in cst.SPRING_JOINTS],
        dtype=np.int64,
    )


def _mujoco_functions(names: Sequence[str] = kernels.MJ_FUNCTIONS) -> NDArray[np.int64] | None:
    """Addresses of the MuJoCo C functions ``names`` (default
    :data:`hlip.robots.cassie.kernels.MJ_FUNCTIONS`) in the library the bindings load
    (:func:`hlip.robots.mujoco_native.addresses`); None when it is not found."""
    try:
        return mujoco_native.addresses(names)
    except (OSError, AttributeError):
        return None


# per stance set (sides): the feet indices for the contact kernel and the (row offset, kind) list
_CONTACT_LAYOUT: dict[tuple[str, ...], tuple[NDArray[np.int64], list[tuple[int, int]]]] = {}


@dataclass
class KinematicState:
    """Model quantities at one tick (pelvis-centred world frame, z up). The state and its arrays are
    owned by the :class:`CassieKinematics` that produced them and are overwritten at the next update
    (copy what must outlive the tick).

    Attributes:
        qpos, qvel: Full MuJoCo state used [m, rad] / [m/s, rad/s].
        mass_matrix: M(q), (nv, nv) [kg, kg m^2].
        bias_nm: ``qfrc_bias - qfrc_passive`` (Coriolis, gravity, minus springs and damping), (nv,).
        p_points_m: Positions of :data:`POINTS`, (n_points, 3) [m].
        jac_points: Translational Jacobians of the points, (n_points, 3, nv).
        jdqd_points_m_s2: ``Jdot qdot`` of the points, (n_points, 3) [m/s^2].
        v_points_m_s: Velocities ``J qdot`` of the points, (n_points, 3) [m/s].
        rot_pelvis: Pelvis rotation matrix (3, 3).
        p_com_m, v_com_m_s: Whole-robot COM position [m] and velocity [m/s].
        jac_com: COM Jacobian (3, nv).
        plantar_basis: Per side, two unit rows (2, 3) normal to the foot joint axis.
        angmom_com: Whole-robot angular momentum about the COM, world frame [kg m^2/s].
        p_ankle_m: Foot joint anchors (left, right), (2, 3) [m]; with no foot torque the ground
            reaction passes through the ankle, so its ground projection is the H-LIP pivot.
    """

    qpos: FloatArray
    qvel: FloatArray
    mass_matrix: FloatArray
    bias_nm: FloatArray
    p_points_m: FloatArray
    jac_points: FloatArray
    jdqd_points_m_s2: FloatArray
    rot_pelvis: FloatArray
    p_com_m: FloatArray
    v_com_m_s: FloatArray
    jac_com: FloatArray
    plantar_basis: tuple[FloatArray, FloatArray]
    p_ankle_m: FloatArray
    angmom_com: FloatArray
    plantar_bases: FloatArray | None = None  # plantar_basis stacked, (2, 2, 3)
    v_points_m_s: FloatArray | None = None
    # contact_rows' output arrays per stance set, reused at every update of this state
    contact_buffers: dict[tuple[str, ...], tuple[FloatArray, FloatArray]] = field(default_factory=dict)
    # the output blocks' arrays (hlip.robots.cassie.outputs.ssp_outputs / dsp_outputs) per output set
    output_buffers: dict[str, OutputRows] = field(default_factory=dict)

    def loop_rows_full(self) -> tuple[FloatArray, FloatArray]:
        """All 12 loop-closure rows (anchor 1 minus anchor 2, world x, y, z per loop): Jacobian
        (12, nv) and ``Jdot qdot`` (12,) [m/s^2]."""
        j = self.jac_points[I_LOOP_FIRST:]
        jd = self.jdqd_points_m_s2[I_LOOP_FIRST:]
        jac = (j[0::2] - j[1::2]).reshape(-1, j.shape[-1])
        jdqd = (jd[0::2] - jd[1::2]).reshape(-1)
        return jac, jdqd

    def loop_rows(self, out: tuple[FloatArray, FloatArray] | None = None) -> tuple[FloatArray, FloatArray]:
        """The :data:`N_LOOP_ROWS` (10) independent loop-closure rows used by the QP.

        The plantar-rod loop is a planar four-bar (foot crank, plantar rod, foot, all about parallel
        axes): its connect row along the foot joint axis is nearly redundant (singular value ~3e-3
        against ~0.5), so only the two rows normal to that axis are kept; the achilles loop keeps
        all three. Order per side: plantar (2), achilles (3). ``out``: C-contiguous arrays
        (N_LOOP_ROWS, nv) and (N_LOOP_ROWS,) to write into (default: new arrays).
        """
        nv = self.jac_points.shape[-1]
        bases = np.stack(self.plantar_basis) if self.plantar_bases is None else self.plantar_bases
        jac, acc = (np.empty((N_LOOP_ROWS, nv)), np.empty(N_LOOP_ROWS)) if out is None else out
        kernels.loop_rows(self.jac_points, self.jdqd_points_m_s2, bases, jac, acc)
        return jac, acc

    def contact_rows(self, sides: Sequence[str]) -> tuple[FloatArray, FloatArray, list[tuple[int, int]]]:
        """Stance contact rows of the feet ``sides``: per foot the toe's x, y, z rows (kind 3) and the
        heel's normal (world z) and lateral rows (kind 2; lateral = horizontal normal of the heel ->
        toe axis). Returns the Jacobian (5 per foot, nv), ``Jdot qdot`` and ``(row offset, kind)``
        per contact point. All rows are one projection of the stacked point rows; the arrays are this
        state's, overwritten by the next call for the same ``sides``."""
        key = tuple(sides)
        layout = _CONTACT_LAYOUT.get(key)
        if layout is None:
            feet = np.array([0 if side == "left" else 1 for side in key], dtype=np.int64)
            pts = [(5 * k + off, kind) for k in range(len(key)) for off, kind in ((0, 3), (3, 2))]
            layout = _CONTACT_LAYOUT[key] = (feet, pts)
        feet, pts = layout
        out = self.contact_buffers.get(key)  # this state's arrays for the set (no allocation per tick)
        if out is None:
            nv = self.jac_points.shape[-1]
            out = self.contact_buffers[key] = (np.empty((5 * len(feet), nv)), np.empty(5 * len(feet)))
        jac, jdqd = out
        kernels.contact_rows(self.p_points_m, self.jac_points, self.jdqd_points_m_s2, feet, jac, jdqd)
        return jac, jdqd, list(pts)

    def loop_residual_m(self) -> FloatArray:
        """Loop-closure position residual (12,) [m] (anchor 1 minus anchor 2)."""
        p = self.p_points_m[I_LOOP_FIRST:]
        return (p[0::2] - p[1::2]).reshape(-1)


class CassieKinematics:
    """Evaluates :class:`KinematicState` from observations (or from a raw ``qpos``/``qvel``)."""

    def __init__(self, model: mujoco.MjModel, *, with_angular_momentum: bool = False) -> None:
        """``with_angular_momentum``: also evaluate ``angmom_com`` (else zeros)."""
        self.with_angular_momentum = with_angular_momentum
        m = copy.copy(model)
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
            mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        )
        self.model = m
        self.data = mujoco.MjData(m)
        nv = m.nv
        self.nv = nv
        self._foot_geom = {s: cst.foot_collision_geom(m, s) for s in cst.SIDES}
        self._foot_body = {s: m.body(cst.body(s, cst.FOOT_BODY)).id for s in cst.SIDES}
        self._hip_joint = {s: m.joint(cst.joint(s, cst.HIP_PITCH_JOINT)).id for s in cst.SIDES}
        self._foot_joint = {s: m.joint(cst.joint(s, cst.FOOT_JOINT)).id for s in cst.SIDES}
        self._foot_joints = np.array([self._foot_joint[s] for s in cst.SIDES], dtype=np.int64)
        self._hip_body = {s: m.body(cst.body(s, cst.HIP_PITCH_BODY)).id for s in cst.SIDES}
        # Loop anchors: connect equality k: anchor eq_data[0:3] in body1, eq_data[3:6] in body2.
        self._loops: list[tuple[int, FloatArray, int, FloatArray]] = []
        for side in cst.SIDES:
            for b1, b2 in cst.LOOP_BODIES:
                id1, id2 = m.body(cst.body(side, b1)).id, m.body(cst.body(side, b2)).id
                k = [e for e in range(m.neq) if m.eq_obj1id[e] == id1 and m.eq_obj2id[e] == id2]
                if len(k) != 1:
                    raise LookupError(f"no connect equality between {b1!r} and {b2!r} on the {side}")
                self._loops.append((id1, m.eq_data[k[0], 0:3].copy(), id2, m.eq_data[k[0], 3:6].copy()))
        # Every point as (body, offset in the body frame), fixed by the model.
        bodies: list[int] = []
        offsets: list[FloatArray] = []
        h = cst.FOOT_CAPSULE_HALF_LENGTH_M
        for side in cst.SIDES:
            g = self._foot_geom[side]
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, m.geom_quat[g])
            axis = rot.reshape(3, 3)[:, 2]  # capsule axis, heel -> toe (the model's fromto)
            for sign in (1.0, -1.0):
                bodies.append(self._foot_body[side])
                offsets.append(m.geom_pos[g] + sign * h * axis)
        for side in cst.SIDES:
            bodies.append(self._hip_body[side])
            offsets.append(m.jnt_pos[self._hip_joint[side]].copy())
        for id1, a1, id2, a2 in self._loops:
            bodies += [id1, id2]
            offsets += [a1, a2]
        self._bodies = np.array(bodies, dtype=np.int64)
        self._offsets = np.array(offsets)
        # Ancestry mask: dof i moves point k iff the dof's body is the point's body or an ancestor.
        anc = np.zeros((m.nbody, nv), dtype=bool)
        for b in range(m.nbody):
            x = b
            while x > 0:
                anc[b, m.dof_bodyid == x] = True
                x = m.body_parentid[x]
        self._mask = np.ascontiguousarray(anc[self._bodies])  # (n_points, nv)
        self._P = np.zeros((len(bodies), 3))
        self._jdqd = np.zeros((len(bodies), 3))
        self._V = np.zeros((len(bodies), 3))
        self._bases = np.zeros((2, 2, 3))
        self._M = np.zeros((nv, nv))
        self._Jcom = np.zeros((3, nv))
        # the COM Jacobian and angular momentum come from M's free-joint rows (kernels.com_momentum)
        if not (m.njnt and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and m.jnt_bodyid[0] == 1):
            raise ValueError("the root body's free joint must be the model's first joint")
        self._mass = float(m.body_subtreemass[1])
        self._J = np.zeros((len(bodies), 3, nv))
        self._g = np.asarray(m.opt.gravity, float).copy()
        # views of the MjData arrays read every tick (each attribute access builds a new numpy view,
        # ~0.5 us): taken once, valid as long as self.data lives (its buffers never move)
        d = self.data
        self._d_qpos, self._d_qvel, self._d_qacc = d.qpos, d.qvel, d.qacc
        self._d_xpos, self._d_xmat, self._d_com = d.xpos, d.xmat, d.subtree_com[1]
        self._d_cdof, self._d_cvel, self._d_cacc = d.cdof, d.cvel, d.cacc
        self._d_cdof_dot = d.cdof_dot
        self._tree = kernels.tree_arrays(m)  # (kernels.bias_accelerations)
        self._d_bias, self._d_passive = d.qfrc_bias, d.qfrc_passive
        self._d_xaxis, self._d_xanchor = d.xaxis, d.xanchor
        self._rot_pelvis = d.xmat[1].reshape(3, 3)
        # the compiled update (kernels.kinematics_update) calls MuJoCo's C functions by address;
        # without the shared library (not found next to the bindings) the Python path runs
        self._mj_fn = _mujoco_functions()
        self._mj_ptr = (int(getattr(m, "_address", 0)), int(getattr(d, "_address", 0)))
        # the object whose addresses _mj_ptr holds, by id (not by reference: a deep copy of this
        # object gets a new MjData and the old addresses; _live() then tells it not to use them)
        self._ptr_owner = id(d)
        # M's sparse factor (views of the MjData's qLD / qLDiagInv, refreshed by mj_fwdPosition) and
        # its sparsity: the mass solves of the QP, in compiled code (wbc.kernels.ldl_solve_t)
        self._mass_structure = wbc_kernels.mass_structure(m.M_rownnz, m.M_rowadr, m.M_colind)
        self._solve_c = (d.qLD, d.qLDiagInv, self._mass_structure)
        self._solve_out: dict[int, tuple[FloatArray, FloatArray]] = {}
        # the one state this object updates in place (see _evaluate)
        self._bias, self._pcom, self._vcom = np.zeros(nv), np.zeros(3), np.zeros(3)
        self._ankle, self._angmom = np.zeros((2, 3)), np.zeros(3)
        self._angmom_out = self._angmom if with_angular_momentum else np.zeros(0)  # (the kernel's)
        self._state = KinematicState(
            qpos=self._d_qpos,
            qvel=self._d_qvel,
            mass_matrix=self._M,
            bias_nm=self._bias,
            p_points_m=self._P,
            jac_points=self._J,
            jdqd_points_m_s2=self._jdqd,
            rot_pelvis=self._rot_pelvis,
            p_com_m=self._pcom,
            v_com_m_s=self._vcom,
            jac_com=self._Jcom,
            plantar_basis=(self._bases[0], self._bases[1]),
            plantar_bases=self._bases,
            v_points_m_s=self._V,
            p_ankle_m=self._ankle,
            angmom_com=self._angmom,
        )
        # the compiled update's float arrays as one address table (kernels.kinematics_update_table;
        # all of them live as long as this object: its own and views of self.data's buffers)
        self._kin_arrays = (
            self._d_qpos, self._d_qvel, self._d_qacc, self._M, self._Jcom, self._angmom_out,
            self._d_xpos, self._d_xmat, self._d_com, self._d_cdof, self._d_cvel,
            self._d_cacc, self._offsets, self._g, self._P, self._J, self._V, self._jdqd,
            self._d_xaxis, self._d_xanchor, self._bases, self._ankle, self._d_bias, self._d_passive,
            self._bias, self._pcom, self._vcom, self._d_cdof_dot,
        )  # fmt: skip
        self._kin_table = kernels.array_table(self._kin_arrays)
        # update's compiled call: whether it can run (the functions found, the objects' addresses
        # known) and its arguments before and after the sample's arrays
        self._compiled_ok = self._mj_fn is not None and all(self._mj_ptr)
        self._kin_head = (self._mj_fn, self._mj_ptr[0], self._mj_ptr[1], self._kin_table, self._mass)
        self._kin_tail = (self._bodies, self._mask, self._foot_joints, self._tree)

    def solve_mass(self, Y: FloatArray) -> FloatArray:
        """Rows ``Y M^-1`` for rows ``Y`` (k, nv), with MuJoCo's sparse factorization of M at the
        last update (:func:`hlip.wbc.kernels.ldl_solve_t` on ``Y^T``: the arithmetic of the fused
        tick's solve, bit for bit). The result is an array of this object's, overwritten by the
        next call with the same number of rows (no allocation per tick)."""
        out = self._solve_out.get(Y.shape[0])
        if out is None:
            out = self._solve_out[Y.shape[0]] = (
                np.empty((Y.shape[0], self.nv)),
                np.empty((self.nv, Y.shape[0])),
            )
        X, XT = out
        XT[:] = Y.T
        wbc_kernels.ldl_solve_t(self._solve_c[0], self._solve_c[1], self._mass_structure, XT)
        X[:] = XT.T
        return X

    def _live(self) -> bool:
        """Whether the addresses of the compiled path are this object's MjData's (False in a deep
        copy, which then takes the bindings' path)."""
        return id(self.data) == self._ptr_owner

    @property
    def solve_mass_c(self) -> tuple[FloatArray, FloatArray, NDArray[np.int64]] | None:
        """``(qLD, qLDiagInv, structure)``: M's sparse factor at the last update (views of this
        object's MjData) and its sparsity, :meth:`solve_mass` for compiled callers
        (:attr:`hlip.wbc.qp.QPInputs.mass_solve_c`, :func:`hlip.wbc.kernels.ldl_solve_t`); None in
        a copy of this object (whose compiled kinematics path is off too)."""
        return self._solve_c if self._live() else None

    def update(self, obs: Observation) -> KinematicState:
        """Model state from a sensor sample (pelvis at the origin): one compiled call
        (:func:`hlip.robots.cassie.kernels.kinematics_update`, its float arrays by an address table:
        :func:`~hlip.robots.cassie.kernels.kinematics_update_table`; the same MuJoCo calls and
        kernels as :meth:`update_python`, bit for bit)."""
        # (the call's constant arguments as two tuples and the checks as one flag and one id
        # compare, read once: ~0.3 us of attribute reads and calls a tick)
        if self._compiled_ok and id(self.data) == self._ptr_owner:
            kernels.kinematics_update_table(
                *self._kin_head, obs.quat_pelvis_wxyz, obs.q_joints_rad, obs.v_pelvis_in_world_m_s,
                obs.omega_pelvis_in_pelvis_rad_s, obs.qd_joints_rad_s, *self._kin_tail,
            )  # fmt: skip
            return self._state
        return self.update_python(obs)

    def update_python(self, obs: Observation) -> KinematicState:
        """:meth:`update` through MuJoCo's Python bindings (the reference of the compiled path)."""
        # Free-joint qvel: linear velocity in the world frame, angular velocity in the body frame.
        kernels.load_state(
            self._d_qpos, self._d_qvel, obs.quat_pelvis_wxyz, obs.q_joints_rad,
            obs.v_pelvis_in_world_m_s, obs.omega_pelvis_in_pelvis_rad_s, obs.qd_joints_rad_s,
        )  # fmt: skip
        return self._evaluate()

    def update_state(self, qpos: FloatArray, qvel: FloatArray) -> KinematicState:
        """Model state at an explicit ``qpos``/``qvel`` (used by tests and finite differences)."""
        self._d_qpos[:] = qpos
        self._d_qvel[:] = qvel
        return self._evaluate()

    def _evaluate(self) -> KinematicState:
        """The state at the MjData's qpos / qvel, written into this object's arrays (one
        :class:`KinematicState`, updated in place: no allocation per tick)."""
        m, d = self.model, self.data
        # mj_forward's stages the controller reads (kernels.MJ_FUNCTIONS): positions, com, M and its
        # factorization, velocities, passive and bias forces
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_makeM(m, d)
        mujoco.mj_factorM(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_passive(m, d)
        mujoco.mj_rne(m, d, 0, self._d_bias)
        mujoco.mj_fullM(m, d, self._M)
        # Jdot qdot = point acceleration at qacc = 0 (mj_rnePostConstraint's cacc with zero qacc,
        # kernels.bias_accelerations); the world's spatial acceleration carries -gravity, removed
        # at the end.
        self._d_qacc[:] = 0.0
        kernels.bias_accelerations(self._tree, self._d_cdof_dot, self._d_qvel, self._g, self._d_cacc)
        # the COM Jacobian and angular momentum from M (the free joint's rows; kernels.com_momentum)
        kernels.com_momentum(
            self._M, self._mass, self._d_qvel, self._rot_pelvis, self._d_xpos[1], self._d_com, self._Jcom,
            self._angmom_out,
        )  # fmt: skip
        # points, their Jacobians and Jdot qdot from cdof / cvel / cacc (compiled, see kernels.py)
        kernels.point_kinematics(
            self._d_xpos, self._d_xmat, self._d_com, self._d_cdof, self._d_cvel, self._d_cacc,
            self._bodies, self._offsets, self._mask, self._g, self._P, self._J, self._V, self._jdqd,
        )  # fmt: skip
        kernels.foot_frames(
            self._d_xaxis, self._d_xanchor, self._foot_joints, self._bases, self._ankle,
            self._d_bias, self._d_passive, self._bias, self._d_com, self._pcom, self._Jcom,
            self._d_qvel, self._vcom,
        )  # fmt: skip
        return self._state
