"""A private copy of a model whose ``mj_kinematics`` places no geoms but those of chosen bodies.

The estimator keeps two private copies of the Cassie model: the closed-chain solver's
(:mod:`hlip.robots.cassie.closed_chain`: ``mj_kinematics`` twice a tick, the bodies' frames and the
joints' anchors and axes read) and the momentum contact observer's
(:mod:`hlip.robots.cassie.contact_momentum`: ``mj_kinematics``, ``mj_comPos``, ``mj_crb``,
``mj_comVel``, ``mj_passive``, ``mj_rne``, ``mj_mulM``, ``mj_jac`` at the foot geoms' centres).
Neither collides nor renders, yet ``mj_kinematics`` places all 45 geoms of the model, about half of
its cost (about 1.5 us a call on the development machine). MuJoCo's second kinematics pass places a
body's geoms ``body_geomadr[b] .. body_geomadr[b] + body_geomnum[b]``; :func:`without_geoms` sets
``body_geomnum`` to 0 for the other bodies of a copy (MuJoCo's own functions, the bodies' arithmetic
unchanged: the same numbers bit for bit). The other geoms' ``geom_xpos`` / ``geom_xmat`` in that
copy's data stay as they were (zero): nothing reads them. tests/test_geomless.py checks every output
these models' callers read against the full model's at 0 ulp, and that the skipped geoms are
indeed not placed (a MuJoCo that placed them from another table would fail it, not change bits).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable

import mujoco

__all__ = ["without_geoms"]


def without_geoms(model: mujoco.MjModel, keep_bodies: Iterable[int] = ()) -> mujoco.MjModel:
    """A copy of ``model`` (``copy.copy``: its own arrays) in which ``mj_kinematics`` places only the
    geoms of the bodies ``keep_bodies`` (their ``body_geomnum`` kept, every other body's 0). For
    models that run the smooth dynamics only (kinematics, inertia, bias and passive forces,
    Jacobians: no collision, no rendering, no fluid forces): refused with fluid forces on
    (``opt.density`` or ``opt.viscosity`` > 0, which read the geoms)."""
    if model.opt.density > 0.0 or model.opt.viscosity > 0.0:
        raise ValueError("fluid forces read the geoms: keep the model's geoms")
    m = copy.copy(model)
    keep = {int(b) for b in keep_bodies}
    for b in range(m.nbody):
        if b not in keep:
            m.body_geomnum[b] = 0
    return m
