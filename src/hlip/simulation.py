"""Hybrid H-LIP simulation in continuous time and step-to-step rollouts.

Domains alternate SSP (``xddot = lam^2 x``, duration T_SSP) and DSP (``xddot = 0``, duration T_DSP);
at the end of each DSP the support switches (``x <- x - l``, seed Eq. 2) with the step length ``l``
chosen by a stepping policy at the end of the SSP (pre-impact state). Within domains the closed forms
(Eqs. 3-4) are sampled, so the trajectory is exact at every sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hlip.domain import Domain
from hlip.dynamics import dsp_flow, ssp_flow, step_to_step
from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.params import HLIPParams
from hlip.stepping import SteppingController

__all__ = ["HLIPTrajectory", "StepRollout", "rollout", "simulate"]

Policy = SteppingController | Callable[[float, float, Stance, int], float]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class HLIPTrajectory:
    """Sampled hybrid trajectory.

    Attributes:
        t: Time [s], shape (N,).
        domain: 0 for SSP, 1 for DSP, shape (N,).
        stance: Support leg of the SSP the sample belongs to (DSP samples keep the leading SSP's leg).
        x: COM minus stance-foot position [m] (in DSP, relative to the trailing stance foot).
        v: COM velocity [m/s].
        x_pre, v_pre: Pre-impact state of each step [m], [m/s], shape (n_steps,).
        step_length: Step length chosen at each step [m], shape (n_steps,).
        p_stance: Stance-foot position in the world of each step [m], shape (n_steps + 1,).
    """

    t: FloatArray
    domain: NDArray[np.int_]
    stance: NDArray[np.int_]
    x: FloatArray
    v: FloatArray
    x_pre: FloatArray
    v_pre: FloatArray
    step_length: FloatArray
    p_stance: FloatArray

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:.6g}..{self.t[-1]:.6g} s" if self.t.size else "empty"
        return f"HLIPTrajectory({self.t.size} samples, {span}, {self.step_length.size} steps)"

    @property
    def p_com(self) -> FloatArray:
        """COM position in the world [m] (stance-foot positions added back)."""
        step_idx = np.cumsum(np.r_[0, np.diff(self.stance) != 0])
        return self.x + self.p_stance[step_idx]


def _policy_call(policy: Policy, x: float, v: float, stance: Stance, k: int) -> float:
    if isinstance(policy, SteppingController):
        return float(policy.step_length(x, v, stance))
    return float(policy(x, v, stance, k))


def simulate(
    params: HLIPParams,
    x0: float,
    v0: float,
    policy: Policy,
    n_steps: int,
    *,
    stance0: Stance = Stance.LEFT,
    dt: float = 0.005,
) -> HLIPTrajectory:
    """Simulate ``n_steps`` steps from the SSP initial state (x0 [m], v0 [m/s]) of ``stance0``.

    ``policy`` is a :class:`~hlip.stepping.SteppingController` or a callable
    ``(x_pre, v_pre, stance, k) -> step_length``. ``dt`` [s] is the sampling period of the output.
    """
    if n_steps < 1:
        raise InvalidParameter("n_steps", n_steps, ">= 1")
    if not dt > 0:
        raise InvalidParameter("dt", dt, "> 0")
    ts, doms, sts, xs, vs = [], [], [], [], []
    x_pre, v_pre, lengths = np.empty(n_steps), np.empty(n_steps), np.empty(n_steps)
    p_stance = np.empty(n_steps + 1)
    p_stance[0] = 0.0
    n_ssp = max(int(np.ceil(params.t_ssp / dt)), 1)
    n_dsp = max(int(np.ceil(params.t_dsp / dt)), 1) if params.t_dsp > 0 else 0
    t0, x, v, stance = 0.0, float(x0), float(v0), Stance(stance0)
    for k in range(n_steps):
        tau = np.linspace(0.0, params.t_ssp, n_ssp + 1)
        xx, vv = ssp_flow(params, x, v, tau)
        ts.append(t0 + tau)
        doms.append(np.full(tau.size, Domain.SSP))
        sts.append(np.full(tau.size, int(stance)))
        xs.append(xx)
        vs.append(vv)
        x, v = float(xx[-1]), float(vv[-1])
        x_pre[k], v_pre[k] = x, v
        lengths[k] = _policy_call(policy, x, v, stance, k)
        t0 += params.t_ssp
        if n_dsp:
            tau = np.linspace(0.0, params.t_dsp, n_dsp + 1)[1:]
            xx, vv = dsp_flow(x, v, tau)
            ts.append(t0 + tau)
            doms.append(np.full(tau.size, Domain.DSP))
            sts.append(np.full(tau.size, int(stance)))
            xs.append(xx)
            vs.append(vv)
            x, v = float(xx[-1]), float(vv[-1])
            t0 += params.t_dsp
        x -= lengths[k]
        p_stance[k + 1] = p_stance[k] + lengths[k]
        stance = stance.other
    return HLIPTrajectory(
        t=np.concatenate(ts),
        domain=np.concatenate(doms),
        stance=np.concatenate(sts),
        x=np.concatenate(xs),
        v=np.concatenate(vs),
        x_pre=x_pre,
        v_pre=v_pre,
        step_length=lengths,
        p_stance=p_stance,
    )


@dataclass(frozen=True)
class StepRollout:
    """Pre-impact states ``x[k], v[k]`` after k steps and the step length chosen at each of them.

    ``stance[k]`` is the support leg of pre-impact state k. Shapes (n_steps + 1,).
    """

    x: FloatArray
    v: FloatArray
    step_length: FloatArray
    stance: NDArray[np.int_]

    def __repr__(self) -> str:
        n = self.x.size - 1
        return f"StepRollout({n} steps, final pre-impact x = {self.x[-1]:.6g} m, v = {self.v[-1]:.6g} m/s)"


def rollout(
    params: HLIPParams,
    x_pre: float,
    v_pre: float,
    policy: Policy,
    n_steps: int,
    *,
    stance0: Stance = Stance.LEFT,
) -> StepRollout:
    """Iterate the step-to-step map from a pre-impact state for ``n_steps`` steps.

    The last entry's step length is the one the policy would choose there.
    """
    if n_steps < 0:
        raise InvalidParameter("n_steps", n_steps, ">= 0")
    xs, vs, ls = np.empty(n_steps + 1), np.empty(n_steps + 1), np.empty(n_steps + 1)
    sts = np.empty(n_steps + 1, dtype=int)
    x, v, stance = float(x_pre), float(v_pre), Stance(stance0)
    for k in range(n_steps + 1):
        xs[k], vs[k], sts[k] = x, v, int(stance)
        ls[k] = _policy_call(policy, x, v, stance, k)
        xn, vn = step_to_step(params, x, v, ls[k])
        x, v, stance = float(xn), float(vn), stance.other
    return StepRollout(x=xs, v=vs, step_length=ls, stance=sts)
