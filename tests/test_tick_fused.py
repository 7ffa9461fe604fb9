"""The fused tick (:mod:`hlip.robots.cassie.tick_kernels`, ``CassieController(fused=True)``, the
default) gives the reference path's answers (``fused=False``: the same kernels called one by one
from Python) bit for bit, on every tick of closed-loop walks of two compositions: standing, the
sway, the first step, SSP / DSP of both stances, touchdowns and the command's ramp."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hlip.domain import Domain
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController
from hlip.sim.backend import MujocoBackend
from hlip.sim.walk import WalkConfig, controller_config
from hlip.wbc.solvers.dual_active_set import DualActiveSetSolver


@pytest.fixture(scope="module")
def model():
    return load_model()


def _config(sagittal: str, coronal: str, velocity: tuple[float, float], eliminate: bool = False):
    tree = WalkConfig(sagittal=sagittal, coronal=coronal, velocity=velocity, command_time=0.5)
    solver = dataclasses.replace(tree.wbc.solver, eliminate_contacts=eliminate)
    tree = dataclasses.replace(tree, wbc=dataclasses.replace(tree.wbc, solver=solver))
    return dataclasses.replace(controller_config(tree), stand_time_s=0.5, sway_time_s=0.3)


@pytest.mark.parametrize(
    ("sagittal", "coronal", "velocity", "eliminate"),
    [("p2", "p1", (0.2, 0.0), False), ("p1", "p2", (0.0, 0.2), False), ("p2", "p1", (0.2, 0.0), True)],
)
def test_fused_tick_is_the_reference_bit_for_bit(model, sagittal, coronal, velocity, eliminate):
    cfg = _config(sagittal, coronal, velocity, eliminate)
    fused = CassieController(model, cfg)
    ref = CassieController(model, cfg, fused=False)
    assert fused.fused and not ref.fused
    assert fused.solver.eliminate_contacts is ref.solver.eliminate_contacts is eliminate  # type: ignore[attr-defined]
    backend = MujocoBackend(model)
    obs = backend.reset()
    seen: dict[Domain, int] = {}
    stances = set()
    events = 0
    for i in range(int(1.8 / backend.dt_s)):
        ca, ia = fused.step(obs)
        cb, ib = ref.step(obs)
        assert ia.qp is not None and ib.qp is not None
        where = (i, ia.domain)
        assert np.array_equal(ca.torques_nm, cb.torques_nm), where
        assert np.array_equal(ia.qp.z, ib.qp.z), where
        assert ia.qp.iterations == ib.qp.iterations and ia.qp.status == ib.qp.status == "solved", where
        assert ia.qp.problem.V == ib.qp.problem.V and ia.qp.clf_active == ib.qp.clf_active, where
        assert ia.domain == ib.domain and ia.stance == ib.stance and ia.step_event == ib.step_event
        assert np.array_equal(ia.outputs.y, ib.outputs.y), where
        for f in ("H", "g", "A", "b", "C", "u", "lb", "ub"):
            assert np.array_equal(getattr(ia.qp.problem, f), getattr(ib.qp.problem, f)), (where, f)
        pa, pb = fused.last_inputs, ref.last_inputs
        assert pa is not None and pb is not None
        for f in ("e", "edot", "yddot_d", "jac_contact", "jac_holonomic", "eps", "torque_weights"):
            assert np.array_equal(getattr(pa, f), getattr(pb, f)), (where, f)
        seen[ia.domain] = seen.get(ia.domain, 0) + 1
        stances.add(ia.stance)
        events += ia.step_event is not None
        obs = backend.step(ca.torques_nm)
    # every domain, both SSP stances and lift-offs were compared
    assert set(seen) == {Domain.STAND, Domain.SSP, Domain.DSP} and seen[Domain.SSP] > 1000
    assert {s for s in stances if s is not None} == {fused.first_stance, fused.first_stance.other}
    assert events >= 2
    assert fused.n_fail == ref.n_fail == 0


class _PlainActiveSet:
    """The active set without its compiled build."""

    name = "active-set"

    def __init__(self) -> None:
        self.inner = DualActiveSetSolver()

    def solve(self, p, fallback_tau_nm=None):
        return self.inner.solve(p, fallback_tau_nm)


def test_fused_tick_only_where_it_applies(model):
    cfg = _config("p2", "p2", (0.0, 0.0))
    assert CassieController(model, cfg).fused
    # another solver, a Python override of the targets: the reference path
    assert not CassieController(model, cfg, solver=_PlainActiveSet()).fused
    gait = dataclasses.replace(cfg.planner.gait, swing_curvature="qp")
    qp_curv = dataclasses.replace(cfg, planner=dataclasses.replace(cfg.planner, gait=gait))
    assert not CassieController(model, qp_curv).fused
    assert not CassieController(model, cfg, fused=False).fused
