"""The compiled SSP targets (hlip.robots.cassie.kernels.ssp_targets) against the Python trajectory
functions of hlip.planner.trajectories (smooth_blend, leg_length_targets, swing_height_target), the
swing-leg-length-from-height geometry written out on the points, and the step blend of the seed's
smoothing construction, over the whole SSP and past its nominal end, for both swing targets; the
compiled standing / walking-DSP targets (kernels.dsp_targets) against the same formulas; and the
level hip of leg_target="height" inside both kernels against hlip.planner.level_hip_length on the
same points (_level_hip below), bit for bit."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hlip.planner import (
    GaitParams,
    leg_length_targets,
    level_hip_length,
    smooth_blend,
    swing_height_target,
)
from hlip.robots.cassie import kernels, load_model
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.robots.cassie.kinematics import I_HEEL, I_HIP, I_TOE
from hlip.robots.cassie.outputs import dsp_outputs, ssp_outputs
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
    par[kernels.PAR_LIFTOFF] = 1.0 if gp.swing_liftoff == "smooth" else 0.0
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
@pytest.mark.parametrize("liftoff", ["sin2", "smooth"])
def test_ssp_targets_match_the_python_trajectories(state, swing_target, stance, profile, liftoff):
    _, s = state
    gp = dataclasses.replace(GaitParams(), swing_target=swing_target, push_off_m=0.02, swing_liftoff=liftoff)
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
            *bufs, ld, False, s.p_ankle_m, s.p_com_m, 0.0,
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


@pytest.mark.parametrize("case", ["stand", "stand-sway", "dsp", "dsp-profile"])
def test_dsp_targets_match_the_python_formulas(state, case):
    """Standing: legs blended to L0 (smooth_blend over blend_s), pelvis over the feet at minus the
    COM offset plus the sway cubic in y; walking DSP: legs at L0 or the profile's (trailing,
    leading) values, the pelvis rows with zero error and the measured velocity as desired."""
    _, s = state
    out = dsp_outputs(s, standing=True)
    L0, Ll0, Lr0, blend_s = 0.84, 0.80, 0.82, 0.6
    a2, a3, tau = 1.3, -2.1, 0.17
    trail, lead = np.array([0.86, 0.2, -1.0]), np.array([0.83, -0.1, 3.0])
    bufs = [np.full(7, np.nan) for _ in range(5)]
    standing = case.startswith("stand")
    sway_on, profile = case == "stand-sway", case == "dsp-profile"
    for t in (0.0, 0.2, 0.55, 0.9):
        kernels.dsp_targets(
            standing, t, blend_s, L0, Ll0, Lr0, s.p_com_m, sway_on, a2, a3, tau,
            profile, 1, trail, lead, out.y, out.jac, s.qvel, *bufs,
            False, s.p_points_m, s.v_points_m_s, s.p_ankle_m,
        )  # fmt: skip
        yd, ydd, yddd, e, edot = bufs
        ref = np.zeros((3, 7))
        if standing:
            c, dc, ddc = smooth_blend(t, blend_s)
            ref[:, 0] = ((1 - c) * Ll0 + c * L0, dc * (L0 - Ll0), ddc * (L0 - Ll0))
            ref[:, 1] = ((1 - c) * Lr0 + c * L0, dc * (L0 - Lr0), ddc * (L0 - Lr0))
            p, v, a = (a2 * tau**2 + a3 * tau**3, 2 * a2 * tau + 3 * a3 * tau**2, 2 * a2 + 6 * a3 * tau)
            if not sway_on:
                p = v = a = 0.0
            ref[:, 5] = (-s.p_com_m[0], 0.0, 0.0)
            ref[:, 6] = (-s.p_com_m[1] + p, v, a)
        else:
            ref[0, :2] = L0
            if profile:  # the trailing leg is the right one (index 1)
                ref[:, 1], ref[:, 0] = trail, lead
            ref[0, 5:] = out.y[5:]
            ref[1, 5:] = out.jac[5:] @ s.qvel
        for got, want in zip((yd, ydd, yddd), ref, strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=f"{case} t={t}")
        np.testing.assert_allclose(e, out.y - ref[0], atol=1e-12)
        np.testing.assert_allclose(edot, out.jac @ s.qvel - ref[1], atol=1e-11)
        if not standing:
            assert np.all(e[5:] == 0.0) and np.all(np.abs(edot[5:]) < 1e-12)


def _level_hip(s, side, profile, lam2=None):
    """The level hip in Python: :func:`hlip.planner.level_hip_length` of ``profile`` with dx the
    hip-pitch point minus the foot centre in x, c the ankle minus the foot centre, and dxdd the
    H-LIP's ``lambda^2 (x_COM - x_ankle)`` for the SSP stance leg (``lam2`` given), 0 in DSP."""
    P = s.p_points_m
    V = s.v_points_m_s
    ih, it, ie = I_HIP[side], I_TOE[side], I_HEEL[side]
    i_leg = 0 if side == "left" else 1
    fc = 0.5 * (P[it, 0] + P[ie, 0])
    dx = float(P[ih, 0] - fc)
    dxd = float(V[ih, 0] - 0.5 * (V[it, 0] + V[ie, 0]))
    c = float(s.p_ankle_m[i_leg, 0] - fc)
    dxdd = 0.0 if lam2 is None else lam2 * float(s.p_com_m[0] - s.p_ankle_m[i_leg, 0])
    return level_hip_length(profile, dx, dxd, dxdd, c)


@pytest.mark.parametrize("stance", ["left", "right"])
@pytest.mark.parametrize("profile", [False, True])
def test_ssp_level_hip_is_the_controllers_bit_for_bit(state, stance, profile):
    """leg_target="height": the kernel's stance row is the level hip (_level_hip) of the row it
    gives without the flag (the H-LIP's dxdd from lambda^2), exactly; the other rows are those of the
    call without the flag, exactly; e and edot of the stance row follow the new target."""
    ctl, s = state
    gp = dataclasses.replace(GaitParams(), push_off_m=0.02)
    out = ssp_outputs(s, stance)
    par = _par(gp)
    plan, rate, step0 = np.array([0.11, -0.23]), np.array([0.4, -0.2]), np.array([-0.05, 0.21])
    lam2 = ctl.planner.params.lam**2
    leg = 0 if stance == "left" else 1
    for ts in np.linspace(0.0, 1.3 * gp.t_ssp_s, 14):
        rows = {}
        for level in (False, True):
            bufs = [np.full(9, np.nan) for _ in range(5)]
            kernels.ssp_targets(
                par, ts, 0.81, 0.012, profile, 0.85, 0.1, -2.0, plan, rate, 0.04, step0,
                s.p_points_m, s.v_points_m_s, leg, out.y, out.jac, s.qvel,
                *bufs, np.zeros(2), level, s.p_ankle_m, s.p_com_m, lam2,
            )  # fmt: skip
            rows[level] = bufs
        (yd0, ydd0, yddd0, e0, edot0), (yd, ydd, yddd, e, edot) = rows[False], rows[True]
        ref = _level_hip(s, stance, (yd0[0], ydd0[0], yddd0[0]), lam2)
        assert (yd[0], ydd[0], yddd[0]) == ref, f"ts={ts}"
        assert abs(ref[0] - yd0[0]) > 1e-6  # the level hip moves the target on this state
        for got, base in ((yd, yd0), (ydd, ydd0), (yddd, yddd0), (e, e0), (edot, edot0)):
            np.testing.assert_array_equal(got[1:], base[1:])
        assert e[0] == out.y[0] - ref[0]
        np.testing.assert_allclose(edot[0], out.jac[0] @ s.qvel - ref[1], rtol=0, atol=1e-13)


@pytest.mark.parametrize("profile", [False, True])
def test_dsp_level_hip_is_the_controllers_bit_for_bit(state, profile):
    """leg_target="height" in walking DSP: both leg rows are the level hip (_level_hip, dxdd = 0)
    of the rows without the flag, exactly; standing ignores the flag."""
    _, s = state
    out = dsp_outputs(s, standing=True)
    trail, lead = np.array([0.86, 0.2, -1.0]), np.array([0.83, -0.1, 3.0])
    for standing in (False, True):
        rows = {}
        for level in (False, True):
            bufs = [np.full(7, np.nan) for _ in range(5)]
            kernels.dsp_targets(
                standing, 0.3, 0.6, 0.84, 0.80, 0.82, s.p_com_m, False, 0.0, 0.0, 0.0,
                profile, 1, trail, lead, out.y, out.jac, s.qvel, *bufs,
                level, s.p_points_m, s.v_points_m_s, s.p_ankle_m,
            )  # fmt: skip
            rows[level] = bufs
        (yd0, ydd0, yddd0, e0, edot0), (yd, ydd, yddd, e, edot) = rows[False], rows[True]
        if standing:
            for got, base in zip(rows[True], rows[False], strict=True):
                np.testing.assert_array_equal(got, base)
            continue
        for i, side in enumerate(("left", "right")):
            ref = _level_hip(s, side, (yd0[i], ydd0[i], yddd0[i]))
            assert (yd[i], ydd[i], yddd[i]) == ref, side
            assert abs(ref[0] - yd0[i]) > 1e-6
            assert e[i] == out.y[i] - ref[0]
            np.testing.assert_allclose(edot[i], out.jac[i] @ s.qvel - ref[1], rtol=0, atol=1e-13)
        for got, base in ((yd, yd0), (ydd, ydd0), (yddd, yddd0), (e, e0), (edot, edot0)):
            np.testing.assert_array_equal(got[2:], base[2:])


def test_dsp_lead_touchdown_holds_the_leading_leg_at_its_measured_length(state):
    """aslip_mapping.dsp_lead="touchdown": the DSP leading leg's target at the DSP's first tick is its
    measured length (the level hip of the offset profile gives back sqrt(L^2 - dx^2 + c^2 + dx^2 -
    c^2) = L, to 1e-9 m), the offset is held through the DSP (the profile's change only), the
    trailing leg keeps main's target; with "profile" the leading leg's target is main's."""
    from hlip.domain import Domain
    from hlip.planner import AslipMapping, PlannerConfig
    from hlip.sim.walk import WalkConfig, controller_config

    _, s = state
    model = load_model()
    rows = {}
    for lead in ("profile", "touchdown"):
        pl = PlannerConfig(aslip_mapping=AslipMapping(dsp_lead=lead))
        ctl = CassieController(model, controller_config(WalkConfig(planner=pl)))
        ctl.phases.domain, ctl.phases.t_domain = Domain.DSP, 2.0  # trailing (stance) leg: left
        rows[lead] = [ctl._dsp_targets(s, t)[1].copy() for t in (2.0, 2.03)]
        measured = ctl._leg_length_m(s, "right")
    (p0, p1), (t0, t1) = rows["profile"], rows["touchdown"]
    assert t0[1] == pytest.approx(measured, abs=1e-9)
    assert abs(p0[1] - measured) > 1e-3  # (the state is not at the profile's length)
    assert t1[1] - t0[1] == pytest.approx(p1[1] - p0[1], abs=2e-4)  # the offset held (level hip's dx moves)
    assert t0[0] == p0[0] and t1[0] == p1[0]
