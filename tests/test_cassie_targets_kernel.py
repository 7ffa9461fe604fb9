"""The compiled SSP targets (hlip.robots.cassie.kernels.ssp_targets) against the Python trajectory
functions of hlip.planner.trajectories (smooth_blend, leg_length_targets, swing_height_target), the
swing-leg-length-from-height geometry written out on the points, and the step blend of the seed's
smoothing construction, over the whole SSP and past its nominal end, for both swing targets."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hlip.planner import GaitParams, leg_length_targets, smooth_blend, swing_height_target
from hlip.robots.cassie import kernels, load_model
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.robots.cassie.kinematics import I_HEEL, I_HIP, I_TOE
from hlip.robots.cassie.outputs import ssp_outputs
from hlip.sim.backend import MujocoBackend


@pytest.fixture(scope="module")
def state():
    model = load_model()
    backend = MujocoBackend(model)
    obs = backend.reset()
    ctl = CassieController(model, ControllerConfig())
    rng = np.random.default_rng(5)
    s = ctl.kin.update(obs)
    s = ctl.kin.update_state(s.qpos.copy(), 0.5 * rng.standard_normal(model.nv))
    return ctl, s


def _swing_length_reference(s, st: str, sw: str, z: float, dz: float, ddz: float):
    """Swing leg length that puts the swing foot centre at height z above the stance foot."""
    P, V = s.p_points_m, s.v_points_m_s
    fc = 0.5 * (P[I_TOE[sw]] + P[I_HEEL[sw]])
    vfc = 0.5 * (V[I_TOE[sw]] + V[I_HEEL[sw]])
    z_st = 0.5 * (P[I_TOE[st]][2] + P[I_HEEL[st]][2])
    vz_st = 0.5 * (V[I_TOE[st]][2] + V[I_HEEL[st]][2])
    hip, vhip = P[I_HIP[sw]], V[I_HIP[sw]]
    d = np.array([fc[0] - hip[0], fc[1] - hip[1], hip[2] - z_st - z])
    vd = np.array([vfc[0] - vhip[0], vfc[1] - vhip[1], vhip[2] - vz_st - dz])
    L = float(np.linalg.norm(d))
    return L, float(d @ vd) / L, -d[2] * ddz / L


def _par(gp: GaitParams) -> np.ndarray:
    par = np.zeros(kernels.N_PAR)
    par[kernels.PAR_T_SSP], par[kernels.PAR_L0] = gp.t_ssp_s, gp.leg_length_m
    par[kernels.PAR_PUSH_OFF], par[kernels.PAR_TD_EXT] = gp.push_off_m, gp.touchdown_extension_m
    par[kernels.PAR_LATE_EXT], par[kernels.PAR_RETRACTION] = gp.late_extension_m_s, gp.swing_retraction_m
    par[kernels.PAR_Z_END], par[kernels.PAR_LATE_DESCENT] = gp.swing_touchdown_height_m, gp.late_descent_m_s
    par[kernels.PAR_APEX] = gp.swing_apex_m
    par[kernels.PAR_BLEND_S] = gp.blend_fraction * gp.t_ssp_s
    par[kernels.PAR_FOOT_HEIGHT] = 1.0 if gp.swing_target == "foot-height" else 0.0
    return par


def test_the_controller_packs_the_gait_constants_as_the_kernel_reads_them(state):
    ctl, _ = state
    np.testing.assert_array_equal(ctl._gait_par, _par(ctl.cfg.planner.gait))


def test_smooth_blend_matches_the_planner():
    for d in (0.3, 0.2975):
        for s in np.linspace(-0.05, 0.35, 41):
            np.testing.assert_allclose(kernels.smooth_blend(s, d), smooth_blend(s, d), rtol=1e-14, atol=1e-13)


@pytest.mark.parametrize("swing_target", ["foot-height", "profile"])
@pytest.mark.parametrize("stance", ["left", "right"])
@pytest.mark.parametrize("profile", [False, True])
def test_ssp_targets_match_the_python_trajectories(state, swing_target, stance, profile):
    _, s = state
    gp = dataclasses.replace(GaitParams(), swing_target=swing_target, push_off_m=0.02)
    sw = "right" if stance == "left" else "left"
    out = ssp_outputs(s, stance)
    par = _par(gp)
    plan, rate, step0 = np.array([0.11, -0.23]), np.array([0.4, -0.2]), np.array([-0.05, 0.21])
    swing_start, z0, plan_ts = 0.81, 0.012, 0.04
    Lp = (0.85, 0.1, -2.0)
    bufs = [np.full(9, np.nan) for _ in range(5)]
    ld = np.zeros(2)
    for ts in np.linspace(0.0, 1.3 * gp.t_ssp_s, 27):
        kernels.ssp_targets(
            par, ts, swing_start, z0, profile, *Lp, plan, rate, plan_ts, step0,
            s.p_points_m, s.v_points_m_s, 0 if stance == "left" else 1, out.y, out.jac, s.qvel,
            *bufs, ld,
        )  # fmt: skip
        yd, ydd, yddd, e, edot = bufs
        (Ls, Lsd, Lsdd), (Lw, Lwd, Lwdd) = leg_length_targets(gp, ts, swing_start)
        if profile:
            Ls, Lsd, Lsdd = Lp
        if swing_target == "foot-height":
            Lw, Lwd, Lwdd = _swing_length_reference(s, stance, sw, *swing_height_target(gp, ts, z0))
        c, dc, ddc = smooth_blend(ts, gp.blend_fraction * gp.t_ssp_s)
        lk = plan + rate * (ts - plan_ts)
        ref_yd = np.array([Ls, Lw, 0, 0, 0, 0, 0, *((1 - c) * step0 + c * lk)])
        ref_ydd = np.array([Lsd, Lwd, 0, 0, 0, 0, 0, *(dc * (lk - step0) + c * rate)])
        ref_yddd = np.array([Lsdd, Lwdd, 0, 0, 0, 0, 0, *(ddc * (lk - step0) + 2 * dc * rate)])
        for got, ref in ((yd, ref_yd), (ydd, ref_ydd), (yddd, ref_yddd)):
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12, err_msg=f"ts={ts}")
        np.testing.assert_allclose(ld, lk, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(e, out.y - ref_yd, atol=1e-12)
        np.testing.assert_allclose(edot, out.jac @ s.qvel - ref_ydd, atol=1e-11)
        assert math.isfinite(float(yd.sum()))
