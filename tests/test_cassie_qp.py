"""The CLF-QP: its solution satisfies the constraints it was built with, and failures fall back."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from hlip.domain import Domain
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.sim.backend import MujocoBackend
from hlip.wbc.clf import care_solution, clf_terms
from hlip.wbc.qp import build_qp
from hlip.wbc.solvers.proxqp import ProxQPSolver

TOL_DYN = 1e-6  # generalized-force residual [N m]
TOL_ACC = 1e-4  # contact acceleration residual [m/s^2]
TOL_QP = 1e-4  # inequality tolerance (ProxQP eps_abs = 1e-5, scaled rows)


@pytest.fixture(scope="module")
def ticks():
    """QP inputs captured in standing (DSP) and in single support (SSP)."""
    model = load_model()
    backend = MujocoBackend(model)
    obs = backend.reset()
    ctl = CassieController(model, ControllerConfig(stand_time_s=0.3, sway_time_s=0.2))
    captured = {}
    for _ in range(int(0.45 / backend.dt_s)):
        cmd, info = ctl.step(obs)
        if info.domain not in captured:
            # deep copies: the kinematic buffers are reused at the next tick
            captured[info.domain] = copy.deepcopy((ctl.last_inputs, ctl.last_problem, info.qp))
        obs = backend.step(cmd.torques_nm)
    assert Domain.STAND in captured and Domain.SSP in captured
    return captured


@pytest.mark.parametrize("domain", [Domain.STAND, Domain.SSP])
def test_qp_solution_satisfies_its_constraints(ticks, domain):
    inp, prob, res = ticks[domain]
    assert res.ok, res.status
    nu, nc = prob.nu, prob.nc
    tau, f = res.tau_nm, res.f_n
    # torque limits
    assert np.all(np.abs(tau) <= inp.torque_limits_nm + 1e-3)  # [N m]
    # friction pyramid and unilateral normal force per contact point
    mu = inp.weights.mu_friction
    for off, kind in inp.contact_points:
        if kind == 3:
            fx, fy, fz = f[off : off + 3]
            assert fz >= -TOL_QP
            assert abs(fx) <= mu * fz + TOL_QP and abs(fy) <= mu * fz + TOL_QP
        else:
            fz, ft = f[off : off + 2]
            assert fz >= -TOL_QP and abs(ft) <= mu * fz + TOL_QP
    assert f.sum() != 0.0  # the stance feet carry the robot
    # equations of motion with the holonomic (loop + rigid spring) forces
    lam = prob.lam_map @ res.z + prob.lam_offset
    qdd = res.qdd
    residual = (
        inp.mass_matrix @ qdd
        + inp.bias_nm
        - inp.actuation @ tau
        - inp.jac_contact.T @ f
        - inp.jac_holonomic.T @ lam
    )
    assert np.abs(residual).max() < TOL_DYN
    assert np.abs(inp.jac_holonomic @ qdd + inp.jdqd_holonomic).max() < TOL_ACC
    # stance contacts do not accelerate (no slip)
    assert np.abs(inp.jac_contact @ qdd + inp.jdqd_contact).max() < TOL_ACC
    assert res.eq_residual < TOL_ACC
    assert res.ineq_violation < TOL_QP
    # CLF decrease condition (with the slack)
    mu_out = inp.jac_outputs @ qdd + inp.jdqd_outputs - inp.yddot_d
    clf = clf_terms(inp.e, inp.edot, inp.eps)
    assert clf.LfV + clf.LgV @ mu_out <= -clf.decay + res.delta + TOL_QP
    assert res.delta >= -TOL_QP
    assert nu == 10 and nc == (10 if domain == Domain.STAND else 5)


def test_care_solution_and_pd_law_satisfy_the_clf():
    P, c3 = care_solution()
    F = np.array([[0.0, 1.0], [0.0, 0.0]])
    G = np.array([[0.0], [1.0]])
    assert np.abs(F.T @ P + P @ F - P @ G @ G.T @ P + np.eye(2)).max() < 1e-12
    rng = np.random.default_rng(1)
    e, ed, eps = rng.standard_normal(6), rng.standard_normal(6), np.full(6, 0.1)
    t = clf_terms(e, ed, eps)
    assert t.LfV + t.LgV @ t.mu_pd <= -t.decay + 1e-12
    assert t.V > 0 and 0 < c3 < 1


def test_infeasible_qp_falls_back_without_raising(ticks):
    inp, _, _ = ticks[Domain.SSP]
    # zero torque limits cannot hold the robot with the stance foot fixed: infeasible
    bad = dataclasses.replace(inp, torque_limits_nm=np.zeros_like(inp.torque_limits_nm))
    prob = build_qp(bad)
    fallback = np.full(prob.nu, 1.0)
    res = ProxQPSolver(max_iter=50).solve(prob, fallback_tau_nm=fallback)
    assert not res.ok
    assert res.status.startswith("fallback:")
    np.testing.assert_array_equal(res.tau_nm, np.zeros(prob.nu))  # the fallback clipped to the limits


@pytest.mark.parametrize("domain", [Domain.STAND, Domain.SSP])
def test_schur_and_dense_closed_forms_agree(ticks, domain):
    from hlip.wbc.qp import solve_closed_loop_dynamics

    inp, _, _ = ticks[domain]
    assert inp.mass_solve is not None  # the controller uses MuJoCo's sparse factorization
    dense = solve_closed_loop_dynamics(dataclasses.replace(inp, mass_solve=None))
    # the captured mass_solve closes over the controller's live MjData: rebuild it from M instead
    schur = solve_closed_loop_dynamics(
        dataclasses.replace(inp, mass_solve=lambda Y: np.linalg.solve(inp.mass_matrix, Y.T).T)
    )
    for a, b in zip(dense, schur, strict=True):
        assert np.abs(a - b).max() <= 1e-8 * (1.0 + np.abs(a).max())


def _reference_qp(inp):
    """The CLF-QP assembled the straightforward way: dense KKT solve of the closed-loop dynamics,
    explicit maps, rows and bounds (what build_qp computes with the Schur complement and caches)."""
    w = inp.weights
    M, Jh = inp.mass_matrix, inp.jac_holonomic
    nv, nh = M.shape[0], Jh.shape[0]
    nu, nc = inp.actuation.shape[1], inp.jac_contact.shape[0]
    n = nu + nc + 1
    K = np.block([[M, -Jh.T], [Jh, np.zeros((nh, nh))]])
    rhs = np.zeros((nv + nh, n))
    rhs[:nv, :nu] = inp.actuation
    rhs[:nv, nu : nu + nc] = inp.jac_contact.T
    rhs[:nv, -1] = -inp.bias_nm
    rhs[nv:, -1] = -inp.jdqd_holonomic
    X = np.linalg.solve(K, rhs)
    qdd_map, q0 = X[:nv].copy(), X[:nv, -1].copy()
    qdd_map[:, -1] = 0.0
    Ay = inp.jac_outputs @ qdd_map
    by = inp.jac_outputs @ q0 + inp.jdqd_outputs - inp.yddot_d
    clf = clf_terms(inp.e, inp.edot, inp.eps)
    Wy = np.diag(w.tracking * inp.output_weights)
    H = Ay.T @ Wy @ Ay + np.diag(
        np.concatenate([w.torque * inp.torque_weights, np.full(nc, w.force), [w.slack]])
    )
    g = Ay.T @ Wy @ (by - clf.mu_pd)
    g[-1] += w.slack_linear
    A = inp.jac_contact @ qdd_map
    b = -(inp.jac_contact @ q0 + inp.jdqd_contact)
    rows, lb, ub = [], np.full(n, -1e20), np.full(n, 1e20)
    lb[:nu], ub[:nu], lb[-1] = -inp.torque_limits_nm, inp.torque_limits_nm, 0.0
    for off, kind in inp.contact_points:
        zn = nu + off + (2 if kind == 3 else 0)
        lb[zn] = w.min_normal_force_n
        for it in [nu + off, nu + off + 1] if kind == 3 else [nu + off + 1]:
            for sgn in (1.0, -1.0):
                r = np.zeros(n)
                r[it], r[zn] = sgn, -w.mu_friction
                rows.append(r)
    clf_row = clf.LgV @ Ay
    clf_row[-1] = -1.0
    C = np.vstack([*rows, clf_row])
    u = np.zeros(C.shape[0])
    u[-1] = -clf.decay - clf.LfV - clf.LgV @ by
    return {
        "H": H,
        "g": g,
        "A": A,
        "b": b,
        "C": C,
        "u": u,
        "lb": lb,
        "ub": ub,
        "qdd_map": qdd_map,
        "qdd_offset": q0,
        "lam_offset": X[nv:, -1],
    }


@pytest.mark.parametrize("domain", [Domain.STAND, Domain.SSP])
@pytest.mark.parametrize("schur", [True, False])
def test_build_qp_matches_the_dense_reference(ticks, domain, schur):
    inp, _, _ = ticks[domain]
    # the captured mass_solve closes over the controller's live MjData: rebuild it from M
    ms = (lambda Y: np.linalg.solve(inp.mass_matrix, Y.T).T) if schur else None
    prob = build_qp(dataclasses.replace(inp, mass_solve=ms))
    ref = _reference_qp(inp)
    for name, r in ref.items():
        a = getattr(prob, name)
        assert a.shape == r.shape, name
        assert np.abs(a - r).max() <= 1e-7 * (1.0 + np.abs(r).max()), (name, np.abs(a - r).max())
    assert np.all(prob.lo <= -1e19)


def test_clf_terms_match_the_matrix_form():
    """clf_terms (per-output floats) equals V = sum eta^T P eta, LfV = sum (1/eps) eta^T (F^T P + P F) eta,
    LgV = 2 eta^T P G, decay = c3 sum V_i / eps_i, mu_pd = -(1/eps) G^T P eta."""
    P, c3 = care_solution()
    F = np.array([[0.0, 1.0], [0.0, 0.0]])
    G = np.array([0.0, 1.0])
    rng = np.random.default_rng(2)
    e, ed = rng.standard_normal(9), rng.standard_normal(9)
    eps = rng.uniform(0.03, 0.2, 9)
    t = clf_terms(e, ed, eps)
    etas = np.stack([e / eps, ed], axis=1)
    Vi = np.einsum("ni,ij,nj->n", etas, P, etas)
    np.testing.assert_allclose(t.V, Vi.sum(), rtol=1e-12)
    LfV = np.einsum("ni,ij,nj->n", etas, F.T @ P + P @ F, etas) / eps
    np.testing.assert_allclose(t.LfV, LfV.sum(), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(t.LgV, 2.0 * etas @ P @ G, rtol=1e-12)
    np.testing.assert_allclose(t.decay, c3 * (Vi / eps).sum(), rtol=1e-12)
    np.testing.assert_allclose(t.mu_pd, -(etas @ P @ G) / eps, rtol=1e-12)


@pytest.mark.parametrize("domain", [Domain.STAND, Domain.SSP])
def test_osqp_agrees_with_proxqp(ticks, domain):
    """The second solver behind the protocol: OSQP (fresh, then updated in place with the same
    problem, the warm path of every later tick) reaches ProxQP's optimal cost on the captured QPs.

    OSQP is first order (ADMM, eps 1e-5 on scaled residuals): the cost agrees to 1e-4 relative
    (measured <= 3e-5 over a standing and stepping sequence) and the residuals are at OSQP's accuracy
    (measured <= 1e-3 m/s^2 and 2e-3); the torques may differ by a few N m along directions where the
    cost is flat (the torque weight is 1e-4 per (N m)^2)."""
    from hlip.wbc.solvers import make_solver

    _, prob, res = ticks[domain]
    osqp = make_solver("osqp")
    assert osqp.name == "osqp"

    def cost(z: np.ndarray) -> float:
        return float(0.5 * z @ prob.H @ z + prob.g @ z)

    for _ in range(2):  # setup, then the update path
        r = osqp.solve(prob)
        assert r.ok, r.status
        assert abs(cost(r.z) - cost(res.z)) <= 1e-4 * max(1.0, abs(cost(res.z)))
        assert r.eq_residual < 5e-3 and r.ineq_violation < 1e-2


def test_solver_names_are_checked():
    from hlip.errors import InvalidParameter
    from hlip.wbc.solvers import SOLVERS, make_solver

    assert set(SOLVERS) == {"proxqp", "osqp", "daqp", "active-set"}
    with pytest.raises(InvalidParameter, match="'proxqp' or 'osqp' or 'daqp' or 'active-set'"):
        make_solver("cvxopt")


def test_infeasible_qp_falls_back_with_osqp(ticks):
    """OSQP follows the same fallback rule (previous torques, clipped; ok False)."""
    from hlip.wbc.solvers import make_solver

    inp, _, _ = ticks[Domain.SSP]
    bad = dataclasses.replace(inp, torque_limits_nm=np.zeros_like(inp.torque_limits_nm))
    res = make_solver("osqp", max_iter=200).solve(build_qp(bad), fallback_tau_nm=np.full(10, 1.0))
    assert not res.ok and res.status.startswith("fallback:")
    np.testing.assert_array_equal(res.tau_nm, np.zeros(10))
