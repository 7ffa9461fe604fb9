"""The contact-aided InEKF on synthetic trajectories with known truth: consistency (NEES within its
chi-square bounds), contact switching, the Lie-group maps."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from hlip.errors import InvalidParameter
from hlip.sim.estimators.inekf import InEKF, InEKFConfig
from hlip.sim.estimators.lie import exp_sek3, exp_so3, left_jacobian_so3, log_so3, skew

DT = 0.002
G = np.array([0.0, 0.0, -9.81])


def _truth(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A walking-like IMU motion: R(t) = Exp(phi(t)), p(t) with forward motion and bounce.
    Returns R, omega_body, v, p, acceleration (world)."""
    a = np.array([0.1 * math.sin(2.0 * t), 0.08 * math.sin(3.1 * t + 0.4), 0.3 * t + 0.2 * math.sin(1.3 * t)])
    ad = np.array([0.2 * math.cos(2.0 * t), 0.248 * math.cos(3.1 * t + 0.4), 0.3 + 0.26 * math.cos(1.3 * t)])
    R = exp_so3(a)
    omega_world = left_jacobian_so3(a) @ ad  # d/dt Exp(a) = (J_l(a) a_dot)^ Exp(a)
    p = np.array([0.5 * t + 0.03 * math.sin(4 * t), 0.05 * math.sin(2 * t), 0.9 + 0.02 * math.cos(6 * t)])
    v = np.array([0.5 + 0.12 * math.cos(4 * t), 0.1 * math.cos(2 * t), -0.12 * math.sin(6 * t)])
    acc = np.array([-0.48 * math.sin(4 * t), -0.2 * math.sin(2 * t), -0.72 * math.cos(6 * t)])
    return R, R.T @ omega_world, v, p, acc


def _run(seed: int, cfg: InEKFConfig, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """One Monte Carlo run; returns the NEES of (R, v, p) per tick and the velocity errors."""
    rng = np.random.default_rng(seed)
    sig_k = 0.003  # leg-kinematics noise the caller reports (body frame, isotropic)
    # initial estimate drawn from the initial covariance (right-invariant error)
    R0, _, v0, p0, _ = _truth(0.0)
    xi0 = np.concatenate(
        [
            rng.normal(0, cfg.init_orientation_std_rad, 3),
            rng.normal(0, cfg.init_velocity_std_m_s, 3),
            rng.normal(0, cfg.init_position_std_m, 3),
        ]
    )
    dR, vecs = exp_sek3(xi0)
    f = InEKF(cfg, dR @ R0, dR @ v0 + vecs[0], dR @ p0 + vecs[1])
    # true contact points: random walks with the filter's contact density, new ones on each switch
    d = np.zeros((2, 3))
    n = round(duration / DT)
    nees = np.zeros(n)
    verr = np.zeros((n, 3))
    cov = np.broadcast_to(np.eye(3) * sig_k**2, (2, 3, 3)).copy()
    prev = np.zeros(2, bool)
    for k in range(n):
        t = k * DT
        R, _, v, p, _ = _truth(t)
        # contact schedule: 0.35 s single support alternating with 0.05 s double support
        ph = t % 0.8
        contact = np.array([ph < 0.4, ph >= 0.35 or ph < 0.05])
        for j in range(2):
            if contact[j] and not prev[j]:
                d[j] = p + R @ np.array([0.0, 0.1 if j == 0 else -0.1, -0.9]) + rng.normal(0, 0.02, 3)
            elif contact[j]:
                d[j] += rng.normal(0, cfg.contact_velocity_noise_m_s * math.sqrt(DT), 3)
        prev = contact.copy()
        h = np.stack([R.T @ (d[j] - p) + rng.normal(0, sig_k, 3) for j in range(2)])
        h += rng.normal(0, cfg.kinematics_noise_m, (2, 3))
        f.update(contact, h, cov)
        e = f.error_to(R, v, p)
        nees[k] = e @ np.linalg.solve(f.P[:9, :9], e)
        verr[k] = f.v - v
        # IMU sample over [t, t + dt]: exact body rate and specific force at the midpoint
        Rm, wm, _, _, accm = _truth(t + 0.5 * DT)
        gyro = wm + rng.normal(0, cfg.gyro_noise_rad_s, 3)
        accel = Rm.T @ (accm - G) + rng.normal(0, cfg.accel_noise_m_s2, 3)
        f.propagate(gyro, accel, DT)
    return nees, verr


def test_so3_exp_log_and_jacobian() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        phi = rng.normal(0, 1.0, 3)
        R = exp_so3(phi)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.allclose(log_so3(R), phi, atol=1e-9) or np.linalg.norm(phi) > math.pi
        # J_l is the derivative: Exp(phi + eps) ~ Exp(J_l eps) Exp(phi)
        eps = rng.normal(0, 1e-6, 3)
        lhs = exp_so3(phi + eps) @ R.T
        assert np.allclose(log_so3(lhs), left_jacobian_so3(phi) @ eps, atol=1e-11)
    assert np.allclose(skew(np.array([1.0, 2, 3])) @ np.array([4.0, 5, 6]), np.cross([1, 2, 3], [4, 5, 6]))


def test_nees_within_chi_square_bounds() -> None:
    """Monte Carlo NEES of the 9-dim (R, v, p) error: the average over M runs at each tick, times
    M, is chi-square with 9 M dof for a consistent filter; at least 90 % of the ticks must lie in the
    two-sided 99 % interval, and the time-averaged ANEES within 15 % of 9."""
    cfg = InEKFConfig(contact_velocity_noise_m_s=0.01, kinematics_noise_m=0.002)
    m = 16
    runs = [_run(seed, cfg, 1.6) for seed in range(m)]
    nees = np.mean([r[0] for r in runs], axis=0)
    lo, hi = chi2.ppf([0.005, 0.995], 9 * m) / m
    inside = np.mean((nees >= lo) & (nees <= hi))
    assert inside >= 0.9, (inside, float(nees.mean()))
    assert abs(float(nees.mean()) - 9.0) < 0.15 * 9.0


def test_velocity_converges_from_a_wrong_initial_velocity() -> None:
    """Contact updates make the velocity observable: an initial error of about 0.5 m/s (0.3 m/s per
    axis) falls by a factor of 8 or more within 1.6 s."""
    cfg = InEKFConfig(contact_velocity_noise_m_s=0.01, kinematics_noise_m=0.002, init_velocity_std_m_s=0.3)
    _, verr = _run(7, cfg, 1.6)
    first = float(np.linalg.norm(verr[0]))
    last = float(np.sqrt(np.mean(np.sum(verr[-200:] ** 2, axis=1))))
    assert first > 0.2
    assert last < first / 8.0


def test_contact_switching_marginalises_feet() -> None:
    """A foot out of contact has no state: its covariance rows are zero; on touchdown its point is
    p + R h with the position's covariance plus the kinematics'."""
    cfg = InEKFConfig()
    f = InEKF(cfg, np.eye(3), np.zeros(3), np.array([0.0, 0.0, 1.0]))
    cov = np.zeros((2, 3, 3))
    h = np.array([[0.0, 0.1, -0.9], [0.0, -0.1, -0.9]])
    f.update(np.array([True, False]), h, cov)
    assert f.active.tolist() == [True, False]
    assert np.allclose(f.d[0], [0.0, 0.1, 0.1])
    assert np.allclose(f.P[9:12, 9:12], f.P[6:9, 6:9] + np.eye(3) * cfg.kinematics_noise_m**2)
    assert np.all(f.P[12:, :] == 0.0)
    f.update(np.array([False, True]), h, cov)
    assert f.active.tolist() == [False, True]
    assert np.all(f.P[9:12, :] == 0.0)
    assert np.allclose(f.d[1], [0.0, -0.1, 0.1])


def test_config_rejects_negative_noise() -> None:
    with pytest.raises(InvalidParameter, match="gyro_noise_rad_s"):
        InEKFConfig(gyro_noise_rad_s=-1.0)
