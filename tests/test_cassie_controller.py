"""The controller's H-LIP state estimate (CassieController._hlip_state) on states with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from hlip.orbits import Stance
from hlip.planner import PlannerConfig
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.sim.backend import MujocoBackend


@pytest.fixture(scope="module")
def model_and_qpos():
    model = load_model()
    backend = MujocoBackend(model)
    backend.reset()
    return model, backend.data.qpos.copy()


@pytest.mark.parametrize("estimate", ["angular-momentum", "com"])
def test_rigid_translation_gives_the_lip_velocity(model_and_qpos, estimate: str) -> None:
    """The whole robot translating rigidly at v (no joint motion): the COM velocity estimate is v;
    the angular-momentum estimate about the stance pivot is L / (m z0) with L = m r x v, i.e.
    (vx h - x vz, vy h - y vz) / z0 with h the COM height above the pivot, (x, y) the COM offset."""
    model, qpos = model_and_qpos
    ctl = CassieController(model, ControllerConfig(planner=PlannerConfig(velocity_estimate=estimate)))  # type: ignore[arg-type]
    ctl.stance = Stance.LEFT
    v = np.array([0.3, -0.2, 0.05])
    qvel = np.zeros(model.nv)
    qvel[0:3] = v
    s = ctl.kin.update_state(qpos, qvel)
    x, vx, y, vy = ctl._hlip_state(s)
    np.testing.assert_allclose(s.v_com_m_s, v, atol=1e-12)
    if estimate == "com":
        assert (vx, vy) == pytest.approx((v[0], v[1]), abs=1e-12)
    else:
        fc = 0.5 * (s.p_points_m[0] + s.p_points_m[1])  # left toe / heel: the stance foot centre
        h = s.p_com_m[2] - fc[2]
        z0 = ctl.cfg.planner.gait.z0_m
        assert vx == pytest.approx((v[0] * h - x * v[2]) / z0, abs=1e-9)
        assert vy == pytest.approx((v[1] * h - y * v[2]) / z0, abs=1e-9)
        assert abs(h / z0 - 1.0) > 0.01  # the test distinguishes the two estimates
