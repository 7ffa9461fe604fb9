"""The tick's compiled paths give the Python paths' answers bit for bit.

* :func:`hlip.wbc.qp.build_and_solve` with the active set (one compiled call: the stacked right-hand
  sides solved on M's sparse factor, the Schur complement and assembly, the dual active set) against
  :func:`hlip.wbc.qp.build_qp` + ``solver.solve`` on the same inputs;
* :meth:`CassieKinematics.update` (one compiled call: MuJoCo's C functions by address, the point
  kernels) against :meth:`CassieKinematics.update_python` (the bindings);

on the ticks of a walk from standing through stepping (every domain), and on a broken problem (the
same fallback).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from hlip.domain import Domain
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.kinematics import CassieKinematics
from hlip.sim.backend import MujocoBackend
from hlip.sim.walk import WalkConfig, controller_config
from hlip.wbc.qp import QPInputs, QPWorkspace, build_and_solve, build_qp
from hlip.wbc.solvers.dual_active_set import DualActiveSetSolver

STATE_FIELDS = (
    "qpos", "qvel", "mass_matrix", "bias_nm", "p_points_m", "jac_points", "jdqd_points_m_s2",
    "v_points_m_s", "p_com_m", "v_com_m_s", "jac_com", "p_ankle_m", "angmom_com", "plantar_bases",
)  # fmt: skip


class _PlainActiveSet:
    """The active set without its compiled build (build_and_solve then calls build_qp + solve)."""

    name = "active-set"

    def __init__(self) -> None:
        self.inner = DualActiveSetSolver()

    def solve(self, p, fallback_tau_nm=None):
        return self.inner.solve(p, fallback_tau_nm)


@pytest.fixture(scope="module")
def walk():
    """Inputs of a 1.6 s walk (stand 0.5 s, steps at 0.2 m/s from 0.5 s), every 16th tick and every
    2nd DSP tick, with the observations; the two controllers run in lockstep on the first one's torques
    and must agree on every tick."""
    model = load_model()
    backend = MujocoBackend(model)
    tree = WalkConfig(velocity=(0.2, 0.0), command_time=0.5)
    cfg = dataclasses.replace(controller_config(tree), stand_time_s=0.5, sway_time_s=0.3)
    fused = CassieController(model, cfg)
    plain = CassieController(model, cfg, solver=_PlainActiveSet())
    assert fused.kin.solve_mass_c is not None and isinstance(fused.solver, DualActiveSetSolver)
    obs = backend.reset()
    recorded: list[tuple[Domain, QPInputs, object]] = []
    seen: set[Domain] = set()
    for i in range(int(1.6 / backend.dt_s)):
        cf, inf = fused.step(obs)
        cp, inp = plain.step(obs)
        assert inf.qp is not None and inp.qp is not None
        assert np.array_equal(cf.torques_nm, cp.torques_nm), (i, inf.domain)
        assert np.array_equal(inf.qp.z, inp.qp.z) and inf.qp.iterations == inp.qp.iterations
        assert inf.qp.status == inp.qp.status == "solved"
        seen.add(inf.domain)
        if (inf.domain == Domain.DSP and i % 2 == 0) or i % 16 == 0:
            # without the bound mass solve (its deep copy would copy the whole MjData): the test
            # re-evaluates the tick's state on the controller's kinematics and binds it again
            inp_i = dataclasses.replace(fused.last_inputs, mass_solve=None)
            recorded.append((inf.domain, copy.deepcopy(inp_i), copy.deepcopy(obs)))
        obs = backend.step(cf.torques_nm)
    assert seen == {Domain.STAND, Domain.SSP, Domain.DSP}
    return model, fused, recorded


def test_fused_build_and_solve_is_build_qp_then_solve(walk):
    _, ctl, recorded = walk
    solver = DualActiveSetSolver()
    for domain, inp0, obs in recorded:
        # the inputs' matrices are the kinematic state of that tick: re-evaluate it for the mass solve
        ctl.kin.update(obs)
        inp = dataclasses.replace(inp0, mass_solve=ctl.kin.solve_mass)
        a = build_and_solve(inp, QPWorkspace(), solver)
        p = build_qp(inp, QPWorkspace())
        b = solver.solve(p)
        assert a.ok and b.ok, domain
        assert np.array_equal(a.z, b.z) and np.array_equal(a.tau_nm, b.tau_nm), domain
        for f in ("H", "g", "A", "b", "C", "u", "lb", "ub", "qdd_map", "qdd_offset", "lam_map"):
            assert np.array_equal(getattr(a.problem, f), getattr(p, f)), (domain, f)
        assert a.problem.V == p.V and a.iterations == b.iterations


def test_fused_path_falls_back_like_the_plain_one(walk):
    _, ctl, recorded = walk
    _, inp, obs = recorded[-1]
    ctl.kin.update(obs)
    inp = dataclasses.replace(inp, mass_solve=ctl.kin.solve_mass)
    broken = dataclasses.replace(inp, bias_nm=np.full_like(inp.bias_nm, np.nan))
    fallback = np.linspace(-500.0, 500.0, inp.actuation.shape[1])  # clipped to the limits
    solver = DualActiveSetSolver()
    a = build_and_solve(broken, QPWorkspace(), solver, fallback)
    b = solver.solve(build_qp(broken, QPWorkspace()), fallback)
    assert not a.ok and not b.ok and a.status == b.status and a.status.startswith("fallback:")
    assert np.array_equal(a.tau_nm, b.tau_nm)
    assert np.array_equal(a.tau_nm, np.clip(fallback, -inp.torque_limits_nm, inp.torque_limits_nm))


def test_plain_solver_and_no_address_take_the_python_path(walk):
    _, ctl, recorded = walk
    _, inp, obs = recorded[len(recorded) // 2]
    ctl.kin.update(obs)
    inp = dataclasses.replace(inp, mass_solve=ctl.kin.solve_mass)
    ref = DualActiveSetSolver().solve(build_qp(inp, QPWorkspace()))
    no_address = dataclasses.replace(inp, mass_solve_c=None)
    for solver, i in ((_PlainActiveSet(), inp), (DualActiveSetSolver(), no_address)):
        r = build_and_solve(i, QPWorkspace(), solver)
        assert np.array_equal(r.z, ref.z)


@pytest.mark.parametrize("angular_momentum", [True, False])
def test_compiled_kinematics_update_is_the_bindings_path(walk, angular_momentum):
    model, _, recorded = walk
    a = CassieKinematics(model, with_angular_momentum=angular_momentum)
    b = CassieKinematics(model, with_angular_momentum=angular_momentum)
    assert a._mj_fn is not None  # the compiled path runs (the library is found)
    for _, _, obs in recorded[::5]:
        sa, sb = a.update(obs), b.update_python(obs)
        for f in STATE_FIELDS:
            assert np.array_equal(getattr(sa, f), getattr(sb, f)), f
        # the factorization the mass solves use is the same too
        Y = np.arange(3 * model.nv, dtype=float).reshape(3, model.nv)
        assert np.array_equal(a.solve_mass(Y), b.solve_mass(Y))
    if not angular_momentum:
        assert not a._state.angmom_com.any()


def test_a_copy_of_the_kinematics_does_not_use_the_originals_addresses(walk):
    model, _, recorded = walk
    kin = CassieKinematics(model, with_angular_momentum=True)
    _, _, obs0 = recorded[3]
    _, _, obs1 = recorded[-3]
    s0 = copy.deepcopy(kin.update(obs0))
    dup = copy.deepcopy(kin)
    assert kin.solve_mass_c is not None and dup.solve_mass_c is None
    dup.update(obs1)  # the bindings' path on the copy's own MjData
    assert np.array_equal(kin.data.qpos, s0.qpos)  # the original is untouched
    assert np.array_equal(kin.update(obs0).mass_matrix, s0.mass_matrix)
