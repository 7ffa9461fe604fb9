"""The InEKF's structured covariance propagation (``inekf_kernels.propagate_ws``) and contact update
(``update_ws``) against the dense products they replaced (``propagate_ws_dense``,
``update_ws_dense``): on random inputs, and tick by tick on a recorded open-loop run (the
controller on truth, the estimators alongside on the same sensor samples)."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import inekf_dense as dense_kern
from hlip.sim.estimators import inekf_kernels as kern
from hlip.sim.estimators.cassie_inekf import CassieEstimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.estimators.inekf import InEKF
from hlip.sim.walk import WalkConfig, controller_config


@pytest.mark.parametrize("active", [(False, False), (True, False), (True, True)])
def test_structured_propagation_equals_the_dense_products(active: tuple[bool, bool]) -> None:
    """Random state, covariance and IMU sample: mean bit for bit, covariance to 1e-15 relative."""
    rng = np.random.default_rng(7)
    n, nf = 15, 2
    for _ in range(20):
        R0 = np.linalg.qr(rng.standard_normal((3, 3)))[0]
        A = rng.standard_normal((n, n))
        st = [R0, rng.standard_normal(3), rng.standard_normal(3), rng.standard_normal((nf, 3))]
        P0 = A @ A.T * 1e-3
        args = (
            rng.standard_normal(3),
            rng.standard_normal(3) * 9.0,
            5e-4,
            np.array([0.0, 0.0, -9.81]),
            1e-7,
            1e-4,
            1e-3,
        )
        out = []
        for fn in (kern.propagate_ws, dense_kern.propagate_ws_dense):
            R, v, p, d = (x.copy() for x in st)
            P = P0.copy()
            fn(R, v, p, d, np.array(active), P, *args, np.empty(kern.workspace_size(n, nf)))
            out.append((R, v, p, d, P))
        for a, b in zip(out[0][:4], out[1][:4], strict=True):
            np.testing.assert_array_equal(a, b)
        scale = np.abs(out[1][4]).max()
        np.testing.assert_allclose(out[0][4], out[1][4], rtol=0, atol=1e-15 * scale)
        assert not np.array_equal(out[0][4], P0)


@pytest.mark.parametrize("rows", [(True, False), (False, True), (True, True)])
def test_structured_update_equals_the_dense_products(rows: tuple[bool, bool]) -> None:
    """Random state, covariance, foot points and covariances, both feet active: the structured
    update (H's differences, Cholesky gain, Joseph form by n x m x n products) gives the dense
    update's state and covariance to 1e-13 relative, and it does update (the covariance shrinks
    along the measured directions)."""
    rng = np.random.default_rng(11)
    n, nf = 15, 2
    for _ in range(30):
        R0 = np.linalg.qr(rng.standard_normal((3, 3)))[0]
        A = rng.standard_normal((n, n))
        P0 = A @ A.T * 1e-3
        st = [R0, rng.standard_normal(3), rng.standard_normal(3), rng.standard_normal((nf, 3))]
        h = rng.standard_normal((nf, 3)) * 0.5
        C = rng.standard_normal((nf, 3, 3))
        cov = np.einsum("fij,fkj->fik", C, C) * 1e-6
        out = []
        for fn in (kern.update_ws, dense_kern.update_ws_dense):
            R, v, p, d = (x.copy() for x in st)
            P = P0.copy()
            fn(R, v, p, d, np.array([True, True]), P, np.array(rows), h, cov, 1e-6,
               np.full(kern.workspace_size(n, nf), np.nan))  # fmt: skip
            out.append((R, v, p, d, P))
        for a, b in zip(out[0], out[1], strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * np.abs(b).max())
        assert np.trace(out[0][4]) < np.trace(P0)
        np.testing.assert_array_equal(out[0][4], out[0][4].T)


def _fields(est: CassieEstimator, obs: Any) -> dict[str, Any]:
    f = est.filter
    return {
        "q": obs.q_joints_rad, "qd": obs.qd_joints_rad_s, "quat": obs.quat_pelvis_wxyz,
        "v": obs.v_pelvis_in_world_m_s, "R": f.R, "p": f.p, "d": f.d, "P": f.P,
        "active": f.active, "contact": est.contact.contact, "load": est.contact.load_n,
    }  # fmt: skip


def test_structured_run_agrees_with_the_dense_run_to_1e9(monkeypatch: pytest.MonkeyPatch) -> None:
    """Gait 1 from rest, 2 s, noisy sensors, the controller on truth: the default estimator (the
    fused tick, structured propagation) and a staged twin whose filter propagates by the dense
    products, on the same samples: every output and the filter's state within 1e-9 on every tick
    (contact flags equal), and the covariance actually differs in its last bits somewhere."""

    def dense(self: InEKF, gyro: Any, accel: Any, dt_s: float) -> None:
        cfg = self.cfg
        dense_kern.propagate_dense(
            self.R, self.v, self.p, self.d, self.active, self.P,
            np.asarray(gyro, dtype=float), np.asarray(accel, dtype=float), dt_s, self.g,
            cfg.gyro_noise_rad_s**2 * dt_s, cfg.accel_noise_m_s2**2 * dt_s, cfg.contact_velocity_noise_m_s**2,
        )  # fmt: skip

    model = load_model()
    backend = MujocoBackend(model)
    ctl = CassieController(
        model, controller_config(WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0)))
    )
    obs = backend.reset()
    d = backend.data
    mujoco.mj_forward(model, d)
    cfg = EstimatorConfig()
    new = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    old = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    assert new.fused is not None
    monkeypatch.setattr(old.filter, "propagate", dense.__get__(old.filter))
    gear = model.actuator_gear[:, 0]
    worst, differs = 0.0, False
    for i in range(4000):
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
        tau = d.ctrl * gear
        a = _fields(new, new.tick(d, tau))
        b = _fields(old, old.tick_staged(d, tau))
        for key in a:
            if a[key].dtype == bool:
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{key} at tick {i}")
            else:
                err = float(np.max(np.abs(a[key] - b[key])))
                assert err <= 1e-9, f"{key} at tick {i}: {err}"
                worst = max(worst, err)
        differs |= not np.array_equal(a["P"], b["P"])
    assert differs and worst > 0.0
