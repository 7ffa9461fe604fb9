"""The exact QP solvers (the compiled dual active set, DAQP) agree with the reference solver (ProxQP
at a tight tolerance) on recorded ticks of every domain, and fail the way the protocol says.

The problems are recorded in the test: a walk from standing (STAND), through stepping (SSP, DSP)
at 0.2 m/s, a few hundred ticks per domain (the controller's own problems, warm-started
solvers solving them in order as in the loop).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from hlip.domain import Domain
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController
from hlip.sim.backend import MujocoBackend
from hlip.sim.walk import WalkConfig, controller_config
from hlip.wbc.qp import QPProblem
from hlip.wbc.solvers import SOLVERS, make_solver

AGREE = 1e-6  # max |z - z_ref| / max(1, |z_ref|_inf)
MIN_TICKS = 200  # recorded problems per domain


@pytest.fixture(scope="module")
def recorded() -> dict[Domain, list[QPProblem]]:
    """The QPs of a 2.2 s walk (stand 0.5 s, then steps; command 0.2 m/s from 0.5 s) by domain:
    every DSP tick, every 4th of the others (250 STAND, ~750 SSP, ~400 DSP)."""
    model = load_model()
    backend = MujocoBackend(model)
    tree = WalkConfig(velocity=(0.2, 0.0), command_time=0.5)
    cfg = dataclasses.replace(controller_config(tree), stand_time_s=0.5, sway_time_s=0.3)
    ctl = CassieController(model, cfg)
    obs = backend.reset()
    out: dict[Domain, list[QPProblem]] = {Domain.STAND: [], Domain.SSP: [], Domain.DSP: []}
    for i in range(int(2.2 / backend.dt_s)):
        cmd, info = ctl.step(obs)
        if info.domain == Domain.DSP or i % 4 == 0:  # DSP is short (0.05 s a step): every tick
            assert ctl.last_problem is not None
            out[info.domain].append(copy.deepcopy(ctl.last_problem))  # buffers are reused
        obs = backend.step(cmd.torques_nm)
    assert float(backend.data.qpos[2]) > 0.7  # still walking (pelvis height [m])
    return out


@pytest.fixture(scope="module")
def reference(recorded):
    """ProxQP to 1e-11 on every recorded problem (None where it did not converge).

    ProxQP is an iterative method: its distance to the exact solvers' answer scales with its
    tolerance (measured max relative difference over 1143 recorded walk ticks: 8e-7 at eps_abs
    1e-10, 9e-8 at 1e-11, 8e-9 at 1e-12, where it no longer converges on ~10%): the reference
    needs 1e-11 for a 1e-6 comparison to test the exact solvers and not ProxQP."""
    ref = make_solver("proxqp", eps_abs=1e-11, max_iter=100000)
    return {d: [r.z if (r := ref.solve(p)).ok else None for p in probs] for d, probs in recorded.items()}


def test_recorded_domains(recorded):
    for d, probs in recorded.items():
        assert len(probs) >= MIN_TICKS, (d, len(probs))
    assert {p.n for p in recorded[Domain.SSP]} == {16} and {p.n for p in recorded[Domain.DSP]} == {21}


# "active-set+eliminate": the active set with wbc.solver.eliminate_contacts (the contact equalities
# solved out before the dual method)
_SETTINGS = {"active-set+eliminate": ("active-set", {"eliminate_contacts": True})}


def _make(name: str, **settings):
    name, extra = _SETTINGS.get(name, (name, {}))
    return make_solver(name, **settings, **extra)


@pytest.mark.parametrize("name", ["active-set", "active-set+eliminate", "daqp"])
@pytest.mark.parametrize("domain", [Domain.STAND, Domain.SSP, Domain.DSP])
def test_solver_agrees_with_proxqp(recorded, reference, name, domain):
    solver = _make(name, eps_abs=1e-9)
    n_ref = 0
    worst = 0.0
    for p, z_ref in zip(recorded[domain], reference[domain], strict=True):
        r = solver.solve(p)
        assert r.ok, r.status
        # the answer is a KKT point: feasible to rounding
        assert r.eq_residual < 1e-8 and r.ineq_violation < 1e-8
        if z_ref is None:
            continue
        n_ref += 1
        worst = max(worst, float(np.abs(r.z - z_ref).max() / max(1.0, np.abs(z_ref).max())))
    assert n_ref >= 0.95 * len(recorded[domain])  # the reference converged on (almost) all
    assert worst <= AGREE, worst


@pytest.mark.parametrize("name", ["active-set", "active-set+eliminate"])
def test_active_set_matches_daqp(recorded, name):
    """Two exact methods, one answer: the active set (either way of taking the contact rows) and
    DAQP agree to 1e-9 relative."""
    a, b = _make(name, eps_abs=1e-10), make_solver("daqp", eps_abs=1e-10)
    for d in (Domain.STAND, Domain.SSP, Domain.DSP):
        for p in recorded[d][::5]:
            za, zb = a.solve(p).z, b.solve(p).z
            assert np.abs(za - zb).max() <= 1e-9 * max(1.0, np.abs(zb).max())


@pytest.mark.parametrize("name", ["active-set", "daqp"])
def test_infeasible_qp_falls_back(recorded, name):
    """Torques and contact forces all held at zero cannot keep the stance foot from accelerating
    (gravity): the fallback (previous torques clipped to the zero limits, ok False, status prefixed
    'fallback:')."""
    p = recorded[Domain.SSP][50]
    fixed = np.arange(p.n) < p.nu + p.nc
    bad = dataclasses.replace(p, lb=np.where(fixed, 0.0, p.lb), ub=np.where(fixed, 0.0, p.ub))
    assert np.abs(bad.b).max() > 1.0  # the contact rows need forces or torques [m/s^2]
    res = make_solver(name).solve(bad, fallback_tau_nm=np.full(p.nu, 1.0))
    assert not res.ok and res.status.startswith("fallback:"), res.status
    np.testing.assert_array_equal(res.tau_nm, np.zeros(p.nu))


def test_active_set_not_convex_falls_back(recorded):
    p = recorded[Domain.SSP][10]
    bad = dataclasses.replace(p, H=-p.H)
    res = make_solver("active-set").solve(bad)
    assert not res.ok and res.status == "fallback:not-convex"


def test_solvers_registered():
    assert {"proxqp", "osqp", "daqp", "active-set"} <= set(SOLVERS)
    assert make_solver("active-set").name == "active-set" and make_solver("daqp").name == "daqp"


def test_problem_unchanged_by_solver(recorded):
    """Solving does not modify the problem (the solvers copy what they reorder)."""
    p = recorded[Domain.DSP][3]
    before = copy.deepcopy(p)
    for name in ("active-set", "daqp"):
        make_solver(name).solve(p)
    for f in ("H", "g", "A", "b", "C", "lo", "u", "lb", "ub"):
        np.testing.assert_array_equal(getattr(p, f), getattr(before, f))
