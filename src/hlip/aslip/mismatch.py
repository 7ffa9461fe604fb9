"""Where the aSLIP and the stepping law's model disagree: the step-to-step mismatch, term by term.

For each measured step (pre-impact state ``X_k = (x, v)`` relative to the stance foot, step length
``u_k``, lift-off state ``X_k^+`` relative to the new stance foot, next pre-impact state ``X_{k+1}``,
durations) and a linear model ``M`` of the step (:class:`hlip.aslip.matching.GaitLinearization`: the
H-LIP of the gait, or the aSLIP map linearised about the gait) the residual of the step-to-step map

    w_k = X_{k+1} - (A X_k + B u_k)

splits exactly into three terms, each expressed at the next pre-impact instant:

* ``dsp``:    ``Phi_M (X_k^+ - D_M(X_k, u_k))``, the DSP flow (with the support switch) of the aSLIP
  against the model's, carried through the model's SSP;
* ``timing``: ``(Phi_M(T_SSP,k+1) - Phi_M) X_k^+``, the SSP lasting its event-timed duration instead of
  the model's;
* ``ssp``:    ``X_{k+1} - Phi_M(T_SSP,k+1) X_k^+``, the SSP flow itself.

The impact map is the identity on the mass state in both models (the mass velocity is continuous; the
landing spring's force jump acts inside the DSP flow), so it contributes nothing by construction. On a
P1 orbit with the deadbeat law ``u = u* + K (X - X*)`` a constant residual ``w`` moves the fixed point by
``e = (I - A - B K)^{-1} w`` and the mean velocity ``u / T`` by ``K e / u*`` (relative), plus
``T_M / T - 1`` from the measured period ``T`` (:func:`velocity_error_terms`). The leg's energy per step
(actuator work on the springs, damping loss) is measured alongside (:func:`leg_energy_per_step`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hlip.aslip.matching import GaitLinearization
from hlip.aslip.model import ASLIPParams, leg_kinematics
from hlip.aslip.sim import SimResult
from hlip.aslip.trajopt import Gait

if TYPE_CHECKING:
    from hlip.aslip.walking import WalkResult

__all__ = [
    "StepMap",
    "StepMismatch",
    "finite_difference_step_map",
    "leg_energy_per_step",
    "step_mismatch",
    "velocity_error_terms",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class StepMismatch:
    """Mean mismatch terms over the measured steps (each a 2-vector ``(x [m], v [m/s])`` at the next
    pre-impact instant) and the means of the measured quantities.

    Attributes:
        dsp, timing, ssp: the three terms (module docstring); total = their sum = the residual ``w``.
        x_pre, v_pre: pre-impact state [m], [m/s]; u: step length [m]; t_ssp, t_dsp: durations [s].
        n: number of steps averaged.
    """

    dsp: FloatArray
    timing: FloatArray
    ssp: FloatArray
    x_pre: float
    v_pre: float
    u: float
    t_ssp: float
    t_dsp: float
    n: int

    @property
    def total(self) -> FloatArray:
        """The step-to-step residual ``w`` [m, m/s]."""
        return np.asarray(self.dsp + self.timing + self.ssp, float)


def _state_at(sim: SimResult, t: float) -> tuple[FloatArray, FloatArray]:
    log = sim.log
    if log is None:
        raise ValueError("the walk must be recorded (record=True)")
    i = int(np.argmin(np.abs(log.t - t)))
    return log.X[:, i], log.feet[:, i]


def step_mismatch(sim: SimResult, model: GaitLinearization, last: int = 3) -> StepMismatch:
    """The mismatch terms of ``model`` averaged over the ``last`` complete step-to-step transitions of a
    recorded walk (steps ``k`` whose next pre-impact state was measured)."""
    steps = sim.steps
    if len(steps) < last + 1:
        raise ValueError(f"need at least {last + 1} steps, got {len(steps)}")
    rows: list[tuple[FloatArray, FloatArray, FloatArray, float, float, float, float, float]] = []
    for j in range(len(steps) - last - 1, len(steps) - 1):
        s, s2 = steps[j], steps[j + 1]
        X = np.array([s.x_pre, s.v_pre])
        Xn = np.array([s2.x_pre, s2.v_pre])
        Xl, feet = _state_at(sim, s2.t)  # lift-off of step j = start of step j + 1
        Xp = np.array([Xl[0] - feet[s2.stance], Xl[2]])
        phi_m = model.ssp_transition(model.t_ssp)
        phi_t = model.ssp_transition(s2.t_ssp)
        dsp = phi_m @ (Xp - model.dsp(X, s.step_length))
        timing = (phi_t - phi_m) @ Xp
        ssp = Xn - phi_t @ Xp
        rows.append((dsp, timing, ssp, s.x_pre, s.v_pre, s.step_length, s2.t_ssp, s.t_dsp))
    vec = [np.mean(np.array([r[k] for r in rows]), axis=0) for k in range(3)]
    sca = [float(np.mean([float(r[k]) for r in rows])) for k in range(3, 8)]
    x_pre, v_pre, u, t_ssp, t_dsp = sca
    return StepMismatch(vec[0], vec[1], vec[2], x_pre, v_pre, u, t_ssp, t_dsp, len(rows))


def velocity_error_terms(mm: StepMismatch, model: GaitLinearization, velocity: float) -> dict[str, float]:
    """Relative P1 velocity error [-] carried by each term (first order, module docstring): ``dsp``,
    ``timing``, ``ssp`` (through ``K (I - A - B K)^{-1}``), ``period`` (``T_M / T - 1``) and their
    sum ``predicted``."""
    K = model.deadbeat_gain()
    G = K @ np.linalg.inv(np.eye(2) - model.A - np.outer(model.B, K))
    u_star = velocity * model.period
    out = {name: float(G @ getattr(mm, name)) / u_star for name in ("dsp", "timing", "ssp")}
    out["period"] = model.period / (mm.t_ssp + mm.t_dsp) - 1.0
    out["predicted"] = sum(out.values())
    return out


def leg_energy_per_step(sim: SimResult, params: ASLIPParams, last: int = 3) -> dict[str, float]:
    """Mean energy per step [J] over the ``last`` steps of a recorded walk: ``actuator`` = work of the
    leg actuators on the springs ``int F L_dot dt`` (stance legs), ``damping`` = loss ``int D s_dot^2
    dt``, each summed over the legs in contact (trapezoid rule on the log)."""
    log = sim.log
    if log is None:
        raise ValueError("the walk must be recorded (record=True)")
    steps = sim.steps[-last:]
    t0, t1 = steps[0].t, steps[-1].t + steps[-1].t_ssp + steps[-1].t_dsp
    m = (log.t >= t0) & (log.t <= t1)
    t, X, F, feet = log.t[m], log.X[:, m], log.F[:, m], log.feet[:, m]
    work = np.zeros_like(t)
    loss = np.zeros_like(t)
    for i in range(2):
        _, _, _, _, _, s_dot = leg_kinematics(X, feet[i], i)
        on = F[i] > 0
        work += np.where(on, F[i] * X[5 + 2 * i], 0.0)
        loss += np.where(on, params.spring.damping(X[4 + 2 * i]) * s_dot**2, 0.0)
    n = len(steps)
    return {"actuator": float(np.trapezoid(work, t)) / n, "damping": float(np.trapezoid(loss, t)) / n}


@dataclass(frozen=True)
class StepMap:
    """The aSLIP's step-to-step map on lift-off states ``X^+ = (xi, v)`` (relative to the stance foot),
    linearised about a converged walk by finite differences: ``dX^+_{k+1} = A dX^+_k + B du_k``.

    Attributes:
        A (2 x 2), B (2,): measured; A_model, B_model: the stepping model's (``D_X Phi``, ``D_u``);
        closed_loop: eigenvalues of ``A + B K Phi`` with the law's gain ``K`` on the pre-impact state
        ``Phi X^+`` (all 0 if the model were exact: the deadbeat law); closed_loop_model: the model's.
    """

    A: FloatArray
    B: FloatArray
    A_model: FloatArray
    B_model: FloatArray
    closed_loop: NDArray[np.complex128]
    closed_loop_model: NDArray[np.complex128]


def finite_difference_step_map(
    walk_result: WalkResult,
    gait: Gait,
    params: ASLIPParams,
    model: GaitLinearization,
    *,
    dx: float = 1e-3,
    dv: float = 1e-2,
    du: float = 1e-3,
) -> StepMap:
    """Linearise the simulated step map about the last complete step of a recorded P1 walk: from its
    lift-off state, one step with the mass moved by ``dx`` [m], sped up by ``dv`` [m/s], or the step
    lengthened by ``du`` [m] (the law's own response to dx, dv is measured and separated). ``gait``,
    ``params``: those of the walk; ``model``: the stepping law's model (its deadbeat gain is the law's
    gain on the pre-impact state for both ``hlip`` choices)."""
    from hlip.aslip.control import WalkingController
    from hlip.aslip.sim import HybridSimulator
    from hlip.aslip.walking import dynamics_for

    sim = walk_result.sim
    s = sim.steps[-2]
    X0, feet = _state_at(sim, s.t)

    class _Offset(WalkingController):
        offset = 0.0

        def step_length_target(self, tau: Any, x_rel: Any, x_dot: Any, stance: int) -> FloatArray:
            return np.asarray(super().step_length_target(tau, x_rel, x_dot, stance) + self.offset, float)

    dyn = dynamics_for(params)

    def one(d: tuple[float, float, float]) -> tuple[FloatArray, float]:
        ctrl = _Offset(
            gait,
            walk_result.orbit,
            walk_result.velocity,
            x_minus_left=walk_result.x_minus_left,
            t_command=-1.0,
            hlip=walk_result.hlip,
            pushoff=walk_result.pushoff,
            indexing=walk_result.indexing,
        )
        ctrl.offset = d[2]
        X = X0.copy()
        X[0] += d[0]
        X[2] += d[1]
        r = HybridSimulator(dyn, ctrl).run(
            X, 2.0, feet=(float(feet[0]), float(feet[1])), stance=s.stance, max_steps=1
        )
        st = r.steps[0]
        Xe, fe = _state_at(r, st.t + st.t_ssp + st.t_dsp)
        return np.array([Xe[0] - fe[1 - s.stance], Xe[2]]), st.step_length

    base, u0 = one((0.0, 0.0, 0.0))
    cols, us = [], []
    for d in ((dx, 0.0, 0.0), (0.0, dv, 0.0), (0.0, 0.0, du)):
        Xn, u = one(d)
        cols.append(Xn - base)
        us.append(u - u0)
    dX = np.array(cols).T  # 2 x 3
    M = np.array([[dx, 0.0, 0.0], [0.0, dv, 0.0], us])
    AB = dX @ np.linalg.inv(M)
    A, B = AB[:, :2], AB[:, 2]
    phi = model.ssp_transition(model.t_ssp)
    Dm = model.dsp_map
    A_m, B_m = Dm[:, :2] @ phi, Dm[:, 2]
    K = model.deadbeat_gain()
    return StepMap(
        A,
        B,
        A_m,
        B_m,
        np.asarray(np.linalg.eigvals(A + np.outer(B, K) @ phi), complex),
        np.asarray(np.linalg.eigvals(A_m + np.outer(B_m, K) @ phi), complex),
    )
