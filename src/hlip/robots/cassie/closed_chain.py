"""Cassie's passive joints from its measured ones: Newton on the ``connect`` loop-closure residuals.

Each leg has two closed loops (the Menagerie model's ``<equality><connect>``): the achilles rod (a ball
joint on the hip-pitch body) closes on the heel spring, and the plantar rod (foot crank, plantar rod)
closes on the foot. The robot measures the motors (hip roll, yaw, pitch, knee, foot), the shin (knee
spring) and the tarsus; the achilles ball, heel spring, foot crank and plantar rod follow from the
loops, as on the robot (the heel spring has no encoder).

Unknowns ``x`` (12: per leg the achilles ball's three rotation DOFs, heel spring, foot crank, plantar
rod); residual ``r(x)`` (12: anchor on body 1 minus anchor on body 2, per loop) in the pelvis frame.
Newton steps ``dx = -(J^T J + mu I)^-1 J^T r`` with ``J = dr/dx`` (a damped least-squares step: the
loops have 10 independent rows; the achilles rod's spin about its own axis moves no anchor and keeps
its previous value, and the plantar loop is planar), started from the previous tick's solution, with
the previous Jacobian while it converges (chord method), until ``max |r| < tol``. Velocities follow
from ``J_x xdot = -J_m qdot_m``. The arithmetic is compiled (:mod:`hlip.robots.cassie.chain_kernels`);
``mj_kinematics`` places the bodies.

The simulated model's loops are soft (``solref 0.005 1``): under load MuJoCo lets the anchors drift
apart by millimetres, so the rigid solution differs from the simulator's passive joints by that
violation (docs/estimation.md has the figures); on configurations that close the loops the
solution agrees to well below 1e-6 rad (tests/test_cassie_closed_chain.py). ``compliant=True``
(the estimator's default, ``estimator.loops``) solves the achilles loops with that softness under the
heel spring's load (:func:`~hlip.robots.cassie.chain_kernels.compliant_loops`), which matches the
simulator under load to 1e-6 rad at rest and 4e-3 rad rms while walking.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.robots.cassie import chain_kernels as ck
from hlip.robots.cassie import spec as cst
from hlip.robots.geomless import without_geoms

__all__ = ["MEASURED_JOINTS", "PASSIVE_JOINTS", "ChainSolution", "ClosedChainSolver"]

FloatArray = NDArray[np.float64]

# per leg, the joints the robot measures (motor encoders, then the shin and tarsus joint encoders)
MEASURED_JOINTS: tuple[str, ...] = ("hip-roll", "hip-yaw", "hip-pitch", "knee", "foot", "shin", "tarsus")
PASSIVE_JOINTS: tuple[str, ...] = ("achilles-rod", "heel-spring", "foot-crank", "plantar-rod")


@dataclass
class ChainSolution:
    """The closed chain at one tick (arrays owned by the solver, overwritten at the next solve).

    Attributes:
        q_joints_rad: All leg joint positions, MuJoCo qpos order after the free joint (28,).
        qd_joints_rad_s: All leg joint velocities, qvel order after the free joint (26,).
        foot_in_pelvis_m: Foot contact points (capsule centres) relative to the IMU site, pelvis
            axes, (2, 3) [m].
        foot_jac_measured: d foot_in_pelvis / d q_measured (2, 3, 7) per leg (loops included).
        heel_jac_measured: d q_heel / d q_measured (2, 7) per leg.
        heel_spring_rad: Heel-spring deflections (left, right) [rad].
        residual_m: Largest loop-closure residual left [m].
        iterations: Newton iterations this tick.
    """

    q_joints_rad: FloatArray
    qd_joints_rad_s: FloatArray
    foot_in_pelvis_m: FloatArray
    foot_jac_measured: FloatArray
    heel_jac_measured: FloatArray
    heel_spring_rad: FloatArray
    residual_m: float
    iterations: int


class ClosedChainSolver:
    """Solve the four loops for the passive joints (both legs at once, on a private ``MjData``).

    Args:
        model: The Cassie model (copied without its geoms: the copy is only used for kinematics).
        tol_m: Residual tolerance [m] (1e-8 m: about 1e-7 rad on the joints).
        max_iterations: Newton iterations per solve at most.
        damping: ``mu`` of the damped least-squares step [m^2].
        compliant: Solve the achilles loops as the model's soft ``connect`` equalities hold them under
            the heel spring's load (:func:`~hlip.robots.cassie.chain_kernels.compliant_loops`: the rod
            stretches by ``c lambda``) instead of rigidly; the plantar loops, which carry no spring
            load, stay rigid.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        tol_m: float = 1e-8,
        max_iterations: int = 20,
        damping: float = 1e-12,
        compliant: bool = False,
    ) -> None:
        self.m = without_geoms(model)  # kinematics only: the bodies' frames (hlip.robots.geomless)
        self.d = mujoco.MjData(self.m)
        self.tol_m, self.max_iterations, self.damping = tol_m, max_iterations, damping
        m = self.m
        jid = {
            s: {n: m.joint(cst.joint(s, n)).id for n in MEASURED_JOINTS + PASSIVE_JOINTS} for s in cst.SIDES
        }
        self.meas_qadr = np.array([m.jnt_qposadr[jid[s][n]] for s in cst.SIDES for n in MEASURED_JOINTS])
        self.meas_dof = np.array([m.jnt_dofadr[jid[s][n]] for s in cst.SIDES for n in MEASURED_JOINTS])
        pas: list[int] = []
        x_qadr: list[int] = []
        x_ball: list[bool] = []
        for s in cst.SIDES:
            for n in PASSIVE_JOINTS:
                j = jid[s][n]
                width = 3 if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL else 1
                pas.extend(range(m.jnt_dofadr[j], m.jnt_dofadr[j] + width))
                x_qadr.extend([int(m.jnt_qposadr[j])] * width)
                x_ball.extend([width == 3] + [False] * (width - 1))
        self.pas_dof = np.array(pas)
        self.x_qadr = np.array(x_qadr, dtype=np.int64)
        self.x_ball = np.array(x_ball, dtype=bool)
        self.n_x = len(pas)
        self.heel_x = np.array(
            [int(np.where(self.pas_dof == m.jnt_dofadr[jid[s]["heel-spring"]])[0][0]) for s in cst.SIDES]
        )
        self.heel_qadr = np.array([m.jnt_qposadr[jid[s]["heel-spring"]] for s in cst.SIDES])
        # columns: passive DOFs, then measured DOFs
        cols = np.concatenate([self.pas_dof, self.meas_dof])
        self.col_jnt = m.dof_jntid[cols].astype(np.int64)
        self.col_body = m.dof_bodyid[cols].astype(np.int64)
        self.col_kind = np.array(
            [0 if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE else 1 for j in self.col_jnt], dtype=np.int64
        )
        self.col_axis = (cols - m.jnt_dofadr[self.col_jnt]).astype(np.int64)
        # ancestor table: does column k move body b?
        anc = np.zeros((m.nbody, cols.size), dtype=bool)
        for b in range(m.nbody):
            chain = set()
            x = b
            while x > 0:
                chain.add(x)
                x = int(m.body_parentid[x])
            anc[b] = [int(cb) in chain for cb in self.col_body]
        self.anc = anc
        # points: loop anchor pairs, then the foot capsule centres
        eqs = [e for e in range(m.neq) if m.eq_type[e] == mujoco.mjtEq.mjEQ_CONNECT]
        self.n_loop = len(eqs)
        bodies: list[int] = []
        local: list[FloatArray] = []
        for e in eqs:
            bodies += [int(m.eq_obj1id[e]), int(m.eq_obj2id[e])]
            local += [m.eq_data[e, 0:3].copy(), m.eq_data[e, 3:6].copy()]
        foot_geoms = [cst.foot_collision_geom(m, s) for s in cst.SIDES]
        self.foot_pts = np.arange(len(bodies), len(bodies) + 2, dtype=np.int64)
        for g in foot_geoms:
            bodies.append(int(m.geom_bodyid[g]))
            local.append(m.geom_pos[g].copy())
        self.pt_body = np.array(bodies, dtype=np.int64)
        self.pt_local = np.array(local)
        self.imu_site = m.site(cst.IMU_SITE).id
        # the achilles loops' soft-constraint model (used when ``compliant``)
        self.compliant = compliant
        ach = [k for k, e in enumerate(eqs) if m.body(int(m.eq_obj1id[e])).name.endswith("achilles-rod")]
        self.ach_loop = np.array(ach, dtype=np.int64)
        self.ach_ball = np.array(
            [m.joint(cst.joint(s, "achilles-rod")).id for s in cst.SIDES], dtype=np.int64
        )
        self.ach_heel_k = np.array([m.jnt_stiffness[jid[s]["heel-spring"]] for s in cst.SIDES])
        self.ach_heel_ref = np.array([m.qpos_spring[m.jnt_qposadr[jid[s]["heel-spring"]]] for s in cst.SIDES])
        iw = m.body_invweight0
        self.ach_weight = np.array([iw[m.eq_obj1id[eqs[k]], 0] + iw[m.eq_obj2id[eqs[k]], 0] for k in ach])
        solref, solimp = m.eq_solref[eqs[ach[0]]], m.eq_solimp[eqs[ach[0]]]
        for k in ach:  # one soft-constraint setting for both loops (the model's)
            same = np.array_equal(m.eq_solref[eqs[k]], solref) and np.array_equal(m.eq_solimp[eqs[k]], solimp)
            if not same:
                raise ValueError("the achilles loops have different solref/solimp")
        if solref[0] <= 0:
            raise ValueError(f"achilles loop solref {solref}: only the (timeconst, dampratio) form")
        # MuJoCo's reference stiffness K = 1 / (dmax^2 timeconst^2 dampratio^2)
        self.ach_stiffness = 1.0 / (solimp[1] ** 2 * solref[0] ** 2 * solref[1] ** 2)
        self.ach_solimp = np.array(solimp[:5], dtype=float)
        self._stretch = np.zeros(len(ach))  # the achilles rods' stretch of the last solve [m]
        d = self.d
        mujoco.mj_resetDataKeyframe(m, d, m.key(cst.KEYFRAME_HOME).id)
        d.qpos[:7] = (0, 0, 0, 1, 0, 0, 0)
        n_pt, n_col = self.pt_body.size, cols.size
        self._pts = np.zeros((n_pt, 3))
        self._jac = np.zeros((n_pt, 3, n_col))
        self._res = np.zeros(3 * self.n_loop)
        self._jl = np.zeros((3 * self.n_loop, n_col))
        self._op = np.zeros((self.n_x, 3 * self.n_loop))
        self._have_op = False
        self._dv = np.zeros(m.nv)
        self._qd_x = np.zeros(self.n_x)
        n_leg = len(MEASURED_JOINTS)
        self.sol = ChainSolution(
            q_joints_rad=np.zeros(m.nq - 7),
            qd_joints_rad_s=np.zeros(m.nv - 6),
            foot_in_pelvis_m=np.zeros((2, 3)),
            foot_jac_measured=np.zeros((2, 3, n_leg)),
            heel_jac_measured=np.zeros((2, n_leg)),
            heel_spring_rad=np.zeros(2),
            residual_m=0.0,
            iterations=0,
        )

    def _terms(self) -> float:
        m, d = self.m, self.d
        mujoco.mj_kinematics(m, d)
        worst = float(
            ck.chain_terms(
                d.xpos, d.xmat, d.xanchor, d.xaxis, self.pt_body, self.pt_local, self.col_kind, self.col_jnt,
                self.col_body, self.col_axis, self.anc, self.n_loop,
                self._pts, self._jac, self._res, self._jl,
            )
        )  # fmt: skip
        if not self.compliant:
            return worst
        return float(
            ck.compliant_loops(
                self._pts, d.xanchor, d.qpos, self.ach_loop, self.ach_ball, self.heel_x, self.heel_qadr,
                self.ach_heel_k, self.ach_heel_ref, self.ach_weight, self.ach_stiffness, self.ach_solimp,
                self._res, self._jl, self._stretch,
            )
        )  # fmt: skip

    def loop_operator(self) -> tuple[FloatArray, FloatArray]:
        """``(op, J_m)`` of the last solve: ``op = (J_x^T J_x + mu I)^-1 J_x^T`` (12, 12) and the loop
        Jacobian's measured columns ``J_m`` (12, 14), so that ``dx/dq_m = -op J_m`` (arrays owned by
        the solver)."""
        return self._op, self._jl[:, self.n_x :]

    def passive_sensitivity(self) -> FloatArray:
        """``dx / dq_m`` of the last solve: the passive DOFs' (:attr:`pas_dof`, 12) sensitivity to the
        measured joints (:attr:`meas_dof`, 14), ``-(J_x^T J_x + mu I)^-1 J_x^T J_m``."""
        return -(self._op @ self._jl[:, self.n_x :])

    def solve(self, q_measured_rad: FloatArray, qd_measured_rad_s: FloatArray) -> ChainSolution:
        """Passive joints, all velocities and the foot kinematics for the measured joints.

        Args:
            q_measured_rad: (14,) left then right leg, :data:`MEASURED_JOINTS` order [rad].
            qd_measured_rad_s: (14,) their velocities [rad/s].
        """
        d = self.d
        if self._have_op:  # predictor: the last solution moved by its sensitivity to the new q_m
            ck.predict_residual(
                self._res, self._jl, self.n_x, np.ascontiguousarray(q_measured_rad, dtype=float), d.qpos,
                self.meas_qadr,
            )  # fmt: skip
            ck.newton_step(self._op, self._res, d.qpos, self.x_qadr, self.x_ball)
        d.qpos[self.meas_qadr] = q_measured_rad
        it = 0
        res = self._terms()
        while res > self.tol_m and it < self.max_iterations:
            if not self._have_op or it >= 2:  # chord steps with the last operator, fresh if slow
                self._op = ck.dls_operator(self._jl, self.n_x, self.damping)
                self._have_op = True
            ck.newton_step(self._op, self._res, d.qpos, self.x_qadr, self.x_ball)
            res = self._terms()
            it += 1
        self._op = ck.dls_operator(self._jl, self.n_x, self.damping)
        sol = self.sol
        ck.chain_outputs(
            self._op, self._jl, self._jac, self.n_x, np.ascontiguousarray(qd_measured_rad_s, dtype=float),
            self.foot_pts, len(MEASURED_JOINTS), self.heel_x, self._qd_x, sol.foot_jac_measured,
            sol.heel_jac_measured,
        )  # fmt: skip
        sol.q_joints_rad[:] = d.qpos[7:]
        qd = self._dv
        qd[self.meas_dof] = qd_measured_rad_s
        qd[self.pas_dof] = self._qd_x
        sol.qd_joints_rad_s[:] = qd[6:]
        qd[:] = 0.0
        sol.foot_in_pelvis_m[:] = self._pts[self.foot_pts] - d.site_xpos[self.imu_site]
        sol.heel_spring_rad[:] = d.qpos[self.heel_qadr]
        sol.residual_m, sol.iterations = res, it
        return sol
