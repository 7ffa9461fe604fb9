"""Plotting primitive for the identified aSLIP leg spring (:mod:`hlip.robots.cassie.leg_spring`).

Draws precomputed data on given axes and returns the artists; creates no figure, never calls ``show()``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes

if TYPE_CHECKING:
    from hlip.robots.cassie.leg_spring import LegSpringFit

__all__ = ["plot_leg_spring"]

_REF_K = 8000.0  # the authors' later constant aSLIP leg [N/m] (reference line only)
_REF_D = 100.0  # ... and its damping [N s/m]


def plot_leg_spring(
    fit: LegSpringFit, ax_k: Axes, ax_d: Axes, *, references: bool = True, n_curve: int = 300
) -> list[Artist]:
    """Stiffness ``K(L)`` on ``ax_k`` and damping ``D(L)`` on ``ax_d`` (log scale): samples as markers,
    fitted polynomials as lines; the damping panel shows the chosen aSLIP damping
    ``2 zeta sqrt(K m)`` and the model's own joint damping seen along the leg.

    Args:
        fit: The identification result.
        ax_k, ax_d: Axes to draw on.
        references: Also draw the authors' later constant leg (8000 N/m, 100 N s/m) as dotted lines.
        n_curve: Points of the fitted curves.

    Returns:
        The artists created.
    """
    spring, model_spring = fit.spring, fit.model_spring
    L = np.linspace(spring.L_range[0], spring.L_range[1], n_curve)
    arts: list[Artist] = []
    arts += ax_k.plot(fit.L, fit.K, "o", ms=3.5, color="C0", label="identified (model)")
    arts += ax_k.plot(
        L, spring.stiffness(L), "-", color="C0", lw=1.2, label=f"fit, degree {fit.stiffness_degree}"
    )
    if references:
        arts.append(ax_k.axhline(_REF_K, ls=":", color="0.4", lw=1.0, label="constant 8000 N/m"))
    ax_k.set_xlabel("leg length $L$ [m]")
    ax_k.set_ylabel("leg stiffness $K(L)$ [N/m]")
    ax_k.grid(True, lw=0.3, alpha=0.5)
    arts.append(ax_k.legend(fontsize="small"))

    zeta = fit.damping_ratio
    arts += ax_d.plot(
        fit.L, fit.D, "o", ms=3.5, color="C1", label=rf"aSLIP $2\zeta\sqrt{{Km}}$, $\zeta$={zeta:g}"
    )
    arts += ax_d.plot(
        L, spring.damping(L), "-", color="C1", lw=1.2, label=f"fit, degree {fit.damping_degree}"
    )
    arts += ax_d.plot(fit.L, fit.D_model, "s", ms=3.0, color="C2", label="model joint damping")
    arts += ax_d.plot(
        L, model_spring.damping(L), "-", color="C2", lw=1.0, label=f"fit, degree {fit.model_damping_degree}"
    )
    if references:
        arts.append(ax_d.axhline(_REF_D, ls=":", color="0.4", lw=1.0, label="constant 100 N s/m"))
    ax_d.set_yscale("log")
    ax_d.set_xlabel("leg length $L$ [m]")
    ax_d.set_ylabel("leg damping $D(L)$ [N s/m]")
    ax_d.grid(True, which="both", lw=0.3, alpha=0.5)
    arts.append(ax_d.legend(fontsize="small"))
    return arts
