"""Period-1 and Period-2 orbits of the H-LIP and their 3D compositions (seed Sec. II-B).

P1 (Theorem 1.1): pre-impact states lie on ``v = sigma1 x``, post-impact states on ``v = -sigma1 x``;
for an average velocity ``v_d`` the pre-impact velocity is Eq. 9,
``v^-* = v_d (T_SSP + T_DSP) / (2 / sigma1 + T_DSP)``, and the step length is ``l = v_d (T_SSP + T_DSP)``.

P2 (Theorem 1.2, Prop. 1.4): pre-impact states lie on ``v = sigma2 x + d2``, post-impact on
``v = -sigma2 x + d2``. The offset for an average velocity ``v_d`` is

    d2 = lam^2 sech^2(lam T_SSP / 2) (T_SSP + T_DSP) v_d / (lam^2 T_DSP + 2 sigma2)

which corrects the seed's Eq. 12 (printed with ``sech`` instead of ``sech^2``; derivation in
docs/theory.md). The family for one ``v_d`` is parametrised by the left-stance pre-impact position.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hlip.dynamics import ssp_flow
from hlip.errors import InvalidParameter
from hlip.params import HLIPParams

__all__ = [
    "BoundaryStates",
    "Orbit",
    "Orbit3D",
    "OrbitKind",
    "P1Orbit",
    "P2Orbit",
    "Stance",
    "compose",
    "p1_boundary_arrays",
    "p1_orbit",
    "p1_pre_impact_velocity",
    "p2_boundary_arrays",
    "p2_d2",
    "p2_orbit",
    "p2_orbit_from_step_width",
]

OrbitKind = Literal["p1", "p2"]


class Stance(IntEnum):
    """Support leg. P2 orbits and controllers are indexed by it (seed's L/R subscripts)."""

    LEFT = 0
    RIGHT = 1

    @property
    def other(self) -> Stance:
        """The other leg (the stance leg after the next support switch)."""
        return Stance.RIGHT if self is Stance.LEFT else Stance.LEFT


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, "a real number") from None
    if not math.isfinite(v):
        raise InvalidParameter(name, value, "finite")
    return v


@dataclass(frozen=True)
class BoundaryStates:
    """SSP boundary states of one stance on an orbit, and the step length taken at its end.

    Attributes:
        x_pre, v_pre: Pre-impact (end of SSP) position [m] and velocity [m/s].
        x_post, v_post: Post-impact (start of SSP) position [m] and velocity [m/s].
        step_length: Step length taken at the end of this stance [m] (new foot minus stance foot).
    """

    x_pre: float
    v_pre: float
    x_post: float
    v_post: float
    step_length: float


@dataclass(frozen=True)
class P1Orbit:
    """A Period-1 orbit (Theorem 1.1): every stance has the same boundary states."""

    params: HLIPParams
    velocity: float  # average velocity v_d [m/s]
    states: BoundaryStates

    kind: Literal["p1"] = "p1"

    def stance(self, stance: Stance) -> BoundaryStates:
        """Boundary states of ``stance`` (the same for both legs)."""
        return self.states

    @property
    def step_length(self) -> float:
        """l = v_d (T_SSP + T_DSP) [m]; equal to Eq. 7 evaluated on the orbit."""
        return self.states.step_length


@dataclass(frozen=True)
class P2Orbit:
    """A Period-2 orbit (Theorem 1.2): left and right stances alternate two boundary-state pairs."""

    params: HLIPParams
    velocity: float  # average velocity v_d [m/s]
    d2: float  # orbital-line offset [m/s] (Eq. 12, corrected)
    left: BoundaryStates
    right: BoundaryStates

    kind: Literal["p2"] = "p2"

    def stance(self, stance: Stance) -> BoundaryStates:
        """Boundary states of ``stance``."""
        return self.left if stance is Stance.LEFT else self.right

    @property
    def step_width(self) -> float:
        """Half the difference of the two step lengths, ``(l_R - l_L) / 2`` [m].

        In the coronal plane (y to the left) a positive value is the nominal separation of the feet.
        """
        return 0.5 * (self.right.step_length - self.left.step_length)


Orbit = P1Orbit | P2Orbit


def p1_pre_impact_velocity(params: HLIPParams, velocity: float) -> float:
    """Eq. 9: pre-impact velocity of the unique P1 orbit of average velocity ``velocity`` [m/s]."""
    return velocity * params.period / (2.0 / params.sigma1 + params.t_dsp)


def p1_orbit(params: HLIPParams, velocity: float) -> P1Orbit:
    """The unique P1 orbit with average velocity ``velocity`` [m/s] (Theorem 1.1, Eq. 9)."""
    vd = _finite("velocity", velocity)
    v_pre = p1_pre_impact_velocity(params, vd)
    x_pre = v_pre / params.sigma1
    states = BoundaryStates(
        x_pre=x_pre, v_pre=v_pre, x_post=-x_pre, v_post=v_pre, step_length=vd * params.period
    )
    return P1Orbit(params=params, velocity=vd, states=states)


def p2_d2(params: HLIPParams, velocity: float) -> float:
    """Offset d2 [m/s] of the P2 orbital lines for average velocity ``velocity`` (Eq. 12, corrected).

    ``d2 = lam^2 sech^2(lam T_SSP/2) (T_SSP + T_DSP) v_d / (lam^2 T_DSP + 2 sigma2)``.
    """
    lam = params.lam
    sech2 = 1.0 / math.cosh(0.5 * lam * params.t_ssp) ** 2
    return lam**2 * sech2 * params.period * velocity / (lam**2 * params.t_dsp + 2.0 * params.sigma2)


def _p2_step_length(params: HLIPParams, x_pre: float, v_pre: float, d2: float) -> float:
    """Eq. 11: ``l2 = x^- + T_DSP v^- + (v^- - d2) / sigma2``."""
    return x_pre + params.t_dsp * v_pre + (v_pre - d2) / params.sigma2


def p2_orbit(params: HLIPParams, velocity: float, x_minus_left: float) -> P2Orbit:
    """The P2 orbit of average velocity ``velocity`` [m/s] whose left-stance pre-impact position is
    ``x_minus_left`` [m] (Theorem 1.2, Prop. 1.4)."""
    vd = _finite("velocity", velocity)
    xl = _finite("x_minus_left", x_minus_left)
    d2 = p2_d2(params, vd)
    vl = params.sigma2 * xl + d2
    l_left = _p2_step_length(params, xl, vl, d2)
    # Right stance: post-impact state after the DSP and the support switch, then one SSP.
    xr_post = xl + params.t_dsp * vl - l_left
    vr_post = vl
    xr_arr, vr_arr = ssp_flow(params, xr_post, vr_post, params.t_ssp)
    xr, vr = float(xr_arr), float(vr_arr)
    l_right = _p2_step_length(params, xr, vr, d2)
    xl_post = xr + params.t_dsp * vr - l_right
    left = BoundaryStates(xl, vl, xl_post, vr, l_left)
    right = BoundaryStates(xr, vr, xr_post, vr_post, l_right)
    return P2Orbit(params=params, velocity=vd, d2=d2, left=left, right=right)


def p2_orbit_from_step_width(params: HLIPParams, velocity: float, step_width: float) -> P2Orbit:
    """The P2 orbit of average velocity ``velocity`` whose step lengths are
    ``l_L = v_d T - w`` and ``l_R = v_d T + w`` (``w`` = ``step_width`` [m], T = T_SSP + T_DSP).

    On the orbit ``l_L = (2 + T_DSP sigma2) x^-_L + T_DSP d2`` (Eq. 11 with ``v = sigma2 x + d2``),
    which is solved for the left pre-impact position.
    """
    vd = _finite("velocity", velocity)
    w = _finite("step_width", step_width)
    d2 = p2_d2(params, vd)
    xl = (vd * params.period - w - params.t_dsp * d2) / (2.0 + params.t_dsp * params.sigma2)
    return p2_orbit(params, vd, xl)


def p1_boundary_arrays(params: HLIPParams, velocity: ArrayLike) -> dict[str, NDArray[np.float64]]:
    """Vectorised :func:`p1_orbit`: boundary states of the P1 orbits for an array of velocities [m/s].

    Returns arrays ``x_pre, v_pre, x_post, v_post, step_length`` broadcast to ``velocity``'s shape
    (Eq. 9 for ``v_pre``, Theorem 1.1 for ``x_pre = v_pre / sigma1`` and ``x_post = -x_pre``).
    """
    vd = np.asarray(velocity, float)
    v_pre = vd * (params.period / (2.0 / params.sigma1 + params.t_dsp))
    x_pre = v_pre / params.sigma1
    return {
        "x_pre": x_pre,
        "v_pre": v_pre,
        "x_post": -x_pre,
        "v_post": v_pre.copy(),
        "step_length": vd * params.period,
    }


def p2_boundary_arrays(
    params: HLIPParams, velocity: ArrayLike, x_minus_left: ArrayLike
) -> dict[str, NDArray[np.float64]]:
    """Vectorised :func:`p2_orbit`: boundary states of P2 orbits for arrays of velocities [m/s] and
    left pre-impact positions [m] (broadcast together).

    Returns ``d2`` and, for ``side`` in ``("left", "right")``, arrays ``{side}_x_pre``, ``{side}_v_pre``,
    ``{side}_x_post``, ``{side}_v_post``, ``{side}_step_length`` (Eqs. 11, 12 corrected, and Eq. 3).
    """
    vd, xl = np.broadcast_arrays(np.asarray(velocity, np.float64), np.asarray(x_minus_left, np.float64))
    d2 = p2_d2(params, 1.0) * vd  # d2 is linear in v_d
    vl = params.sigma2 * xl + d2
    l_left = xl + params.t_dsp * vl + (vl - d2) / params.sigma2
    xr_post = xl + params.t_dsp * vl - l_left
    xr, vr = ssp_flow(params, xr_post, vl, params.t_ssp)
    l_right = xr + params.t_dsp * vr + (vr - d2) / params.sigma2
    xl_post = xr + params.t_dsp * vr - l_right
    return {
        "d2": d2,
        "left_x_pre": xl.copy(),
        "left_v_pre": vl,
        "left_x_post": xl_post,
        "left_v_post": vr.copy(),
        "left_step_length": l_left,
        "right_x_pre": xr,
        "right_v_pre": vr,
        "right_x_post": xr_post,
        "right_v_post": vl.copy(),
        "right_step_length": l_right,
    }


@dataclass(frozen=True)
class Orbit3D:
    """A 3D H-LIP orbit: independent sagittal (x) and coronal (y) orbits (seed 'Orbit Composition').

    ``name`` is the seed's label, e.g. ``"sP1-cP2"``.
    """

    sagittal: Orbit
    coronal: Orbit

    @property
    def name(self) -> str:
        return f"s{self.sagittal.kind.upper()}-c{self.coronal.kind.upper()}"

    @property
    def velocity(self) -> tuple[float, float]:
        """Average velocity (vx, vy) [m/s]."""
        return (self.sagittal.velocity, self.coronal.velocity)


def _plane_orbit(
    params: HLIPParams,
    kind: str,
    velocity: float,
    x_minus_left: float | None,
    step_width: float | None,
    plane: str,
) -> Orbit:
    if kind == "p1":
        return p1_orbit(params, velocity)
    if kind == "p2":
        if x_minus_left is not None and step_width is not None:
            raise InvalidParameter(f"{plane} P2 data", "x_minus_left and step_width", "only one of the two")
        if step_width is not None:
            return p2_orbit_from_step_width(params, velocity, step_width)
        return p2_orbit(params, velocity, 0.0 if x_minus_left is None else x_minus_left)
    raise InvalidParameter(f"{plane} orbit", kind, "'p1' or 'p2'")


def compose(
    sagittal: str,
    coronal: str,
    velocity: tuple[float, float],
    *,
    params: HLIPParams | None = None,
    coronal_params: HLIPParams | None = None,
    sagittal_x_minus_left: float | None = None,
    coronal_x_minus_left: float | None = None,
    coronal_step_width: float | None = None,
) -> Orbit3D:
    """Compose a 3D orbit: ``sagittal``/``coronal`` in {"p1", "p2"}, ``velocity`` = (vx, vy) [m/s].

    The coronal P2 orbit is given by its left pre-impact position or by its step width (see
    :func:`p2_orbit_from_step_width`); a coronal P1 orbit has equal step widths ``l = v_y T`` on both
    stances (zero for ``v_y = 0``: the feet land on one line, see docs/cassie.md for what a robot does).
    """
    ps = params if params is not None else HLIPParams()
    pc = coronal_params if coronal_params is not None else ps
    vx, vy = velocity
    sag = _plane_orbit(ps, sagittal, vx, sagittal_x_minus_left, None, "sagittal")
    cor = _plane_orbit(pc, coronal, vy, coronal_x_minus_left, coronal_step_width, "coronal")
    return Orbit3D(sagittal=sag, coronal=cor)
