"""The SSP tick's compiled scalars (:mod:`hlip.robots.cassie.ssp_setup`, issue 12 eleventh round)
against their Python references, tolerance 0 (the same floats): the stance leg against
``AslipLegProfile.stance_evaluator`` (itself ``stance()`` bit for bit) for the spline mappings, the
H-LIP state against ``CassieController._hlip_state`` and the step law into the plan against
``StepPlanner.desired_steps_into`` / ``desired_steps`` on every SSP tick of a walk, both velocity
estimates; and the controller's median of the late drift's windows against ``np.median``."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from hlip.planner import AslipLegProfile, AslipMapping, GaitParams

GP = GaitParams()


@functools.cache
def _gait():
    from hlip.aslip import get_gait
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    return get_gait(cassie_aslip_params())[0]


SPLINE_MAPPINGS = [
    {},
    {"retime": "measured"},
    {"touchdown_blend": 0.3},
    {"retime": "measured", "touchdown_blend": 0.5, "scale": 0.7},
    {"anchor": "touchdown", "scale": 1.4},
]


@pytest.mark.parametrize(
    "kw", SPLINE_MAPPINGS, ids=lambda kw: ",".join(f"{k}={v}" for k, v in kw.items()) or "default"
)
@pytest.mark.parametrize("t_ssp", [GP.t_ssp_s, 0.3])
def test_compiled_stance_leg_is_the_evaluator_bit_for_bit(kw: dict, t_ssp: float) -> None:
    from hlip.robots.cassie.ssp_setup import stance_leg

    profile = AslipLegProfile.from_gait(_gait(), mapping=AslipMapping(**kw))
    gp = dataclasses.replace(GP, t_ssp_s=t_ssp)
    f = profile.stance_evaluator(gp)
    table = profile.stance_table(gp)
    assert table is not None
    par, xs, cs = table
    rng = np.random.default_rng(21)
    ticks = (np.cumsum(np.full(900, 0.0005)) + 3.1) - 3.1  # the controller's times
    times = [*ticks.tolist(), *rng.uniform(-0.01, 1.2 * t_ssp, 1500).tolist(), *xs.tolist(), 0.0, t_ssp, 1e9]
    n = 0
    for t in times:
        for start in (0.83, 0.86):
            for t_meas in (0.1, 0.5 * t_ssp, 0.32, 0.37):
                got = stance_leg(par, xs, cs, t, start, t_meas)
                ref = f(t, start, t_meas)
                assert got == ref, (t, start, t_meas, got, ref)  # tolerance 0
                n += 1
    assert n == len(times) * 8
    L = [stance_leg(par, xs, cs, t, 0.85, 0.32)[0] for t in ticks[:700]]
    assert max(L) - min(L) > 1e-3  # the profile moves: the comparison is not of constants


def test_actuated_leg_has_no_table() -> None:
    """The actuated leg's reference is not a spline: no compiled table (the controller evaluates
    it in Python)."""
    profile = AslipLegProfile.from_gait(_gait(), mapping=AslipMapping(leg="actuated"))
    assert profile.stance_table(GP) is None


@pytest.mark.parametrize("estimate", ["angular-momentum", "com"])
def test_hlip_state_and_step_law_on_a_walk_are_the_python_ones(estimate: str) -> None:
    """On every SSP tick of a truth-fed walk (stand, step in place, 0.5 m/s from 1.5 s): the
    compiled H-LIP state equals ``_hlip_state``, the plan equals ``desired_steps`` of that state,
    and the stance leg the evaluator's, each to the last bit."""
    from hlip.domain import Domain
    from hlip.planner import PlannerConfig
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController, ControllerConfig
    from hlip.robots.cassie.ssp_setup import ssp_scalars
    from hlip.sim.backend import MujocoBackend
    from hlip.sim.walk import WalkConfig, controller_config

    model = load_model()
    cfg = controller_config(WalkConfig(velocity=(0.5, 0.0), command_time=1.5))
    cfg = dataclasses.replace(cfg, planner=dataclasses.replace(cfg.planner, velocity_estimate=estimate))
    ctl = CassieController(model, cfg)
    assert isinstance(cfg.planner, PlannerConfig) and isinstance(ctl.cfg, ControllerConfig)
    backend = MujocoBackend(model)
    obs = backend.reset()
    checked = 0
    plan = np.zeros(2)
    for _ in range(round(3.2 / backend.dt_s)):
        cmd, info = ctl.step(obs)
        obs_next = backend.step(cmd.torques_nm)
        if info.domain is not Domain.SSP:
            obs = obs_next
            continue
        s = ctl.kin._state
        ts = obs.t_s - ctl.phases.t_domain
        side = 0 if ctl.stance.name == "LEFT" else 1
        saved = ctl._plan_arr.copy(), ctl._plan_rate.copy(), ctl._drift.copy()
        leg = ssp_scalars(ctl._ssp_tab, ts, ctl.stance_start_m, ctl.phases.last_ssp_s, True, True, side)
        ref_state = ctl._hlip_state(s)
        assert tuple(ctl._hlip_now.tolist()) == ref_state
        ctl.planner.desired_steps_into(plan, *ref_state, ts, ctl.stance)
        assert ctl._plan_arr.tolist() == plan.tolist()
        assert tuple(plan.tolist()) == ctl.planner.desired_steps(*ref_state, ts, ctl.stance)
        assert leg == ctl._stance_leg(ts, ctl.stance_start_m, ctl.phases.last_ssp_s)
        ctl._plan_arr[:], ctl._plan_rate[:], ctl._drift[:] = saved  # (the walk goes on as it was)
        checked += 1
        obs = obs_next
    assert checked > 1500  # most of the walk's ticks after the stand


def test_median_of_the_drift_windows_is_numpys() -> None:
    """The drift windows' per-column median (controller._late_drift_close: the planner's
    median_floats per column) is numpy's ``np.median(rows, axis=0)``."""
    from hlip.planner.step_planner import median_floats

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 4, 5, 7):
        for _ in range(200):
            rows = rng.normal(0.0, 0.3, (n, 2)).tolist()
            got = [median_floats([r[k] for r in rows]) for k in (0, 1)]
            assert got == np.median(np.asarray(rows), axis=0).tolist()


def test_entry_point_is_the_dispatchers_function() -> None:
    """``hlip.numba_entry.entry_point``: numba's compiled function of the sample's signature (not the
    dispatcher), giving the dispatcher's answers on the controller's argument types."""
    from hlip.numba_entry import entry_point
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController
    from hlip.robots.cassie.ssp_setup import ssp_scalars
    from hlip.sim.walk import WalkConfig, controller_config

    ctl = CassieController(load_model(), controller_config(WalkConfig()))
    assert ctl._leg_compiled  # (the walk's aSLIP leg: the answers below are not zeros)
    f = entry_point(ssp_scalars, ctl._ssp_tab, 0.0, 0.0, 0.0, False, False, 0, ints=(6,))
    assert f is not ssp_scalars and ctl._ssp_scalars is not ssp_scalars
    rng = np.random.default_rng(5)
    for t, start, t_meas in rng.uniform(0.0, 0.5, (200, 3)).tolist():
        got = f(ctl._ssp_tab, t, start, t_meas, False, True, 1)
        assert got == ssp_scalars(ctl._ssp_tab, t, start, t_meas, False, True, 1)
        assert got[0] > 0.5  # a leg length [m]


def test_compiled_entry_refuses_an_integer_where_a_float_goes() -> None:
    """``hlip.numba_entry.compiled_entry`` after a call: the signature's compiled function when the
    integer scalars sit only at the declared positions; the dispatcher when a float argument came
    as an int (its entry would truncate later floats: 2.75 read as 2) or for a plain callable."""
    from numba import njit

    from hlip.numba_entry import compiled_entry

    @njit
    def scaled(x: np.ndarray, k: int, a: float) -> float:  # pragma: no cover (compiled)
        return float(x[0]) * k + a

    x = np.ones(1)
    scaled(x, 2, 0.5)
    f = compiled_entry(scaled, x, 2, 0.5, ints=(1,))
    assert f is not scaled and f(x, 2, 2.75) == 4.75
    scaled(x, 2, 1)  # an int where the float goes: another signature
    assert compiled_entry(scaled, x, 2, 1, ints=(1,)) is scaled
    assert scaled(x, 2, 2.75) == 4.75

    def plain(*a: object) -> None:
        return None

    assert compiled_entry(plain, x, 2, 0.5, ints=(1,)) is plain


def test_controller_ticks_through_the_compiled_entries() -> None:
    """After SSP and DSP ticks, the controller calls the fused tick kernels' compiled functions of
    their signatures (``_ssp_entry`` / ``_dsp_entry``, resolved from ``tick_kernels``' current
    attributes, the integer arguments at ``SSP_INT_ARGS`` / ``DSP_INT_ARGS``), not the
    dispatchers; a wrapper put in the module's place (a benchmark's timer) is what gets called."""
    from hlip.robots.cassie import load_model, tick_kernels
    from hlip.robots.cassie.controller import CassieController
    from hlip.sim.backend import MujocoBackend
    from hlip.sim.estimators import TruthEstimator
    from hlip.sim.loop import LoopHooks, run_loop
    from hlip.sim.walk import WalkConfig, controller_config

    model = load_model()
    ctl = CassieController(model, controller_config(WalkConfig(velocity=(0.5, 0.0), command_time=0.5)))
    seen: dict[str, int] = {"dsp": 0}
    real = tick_kernels.dsp_tick

    def counted(*a: object) -> object:
        seen["dsp"] += 1
        return real(*a)

    hooks = LoopHooks(lambda *a: None, lambda i, o: False)
    run_loop(MujocoBackend(model), TruthEstimator(), ctl, 3000, hooks)
    for entry, kernel in ((ctl._ssp_entry, tick_kernels.ssp_tick), (ctl._dsp_entry, real)):
        assert entry[0] is kernel and entry[1] is not kernel and callable(entry[1])
    tick_kernels.dsp_tick = counted
    try:
        ctl2 = CassieController(model, controller_config(WalkConfig()))
        run_loop(MujocoBackend(model), TruthEstimator(), ctl2, 20, hooks)
    finally:
        tick_kernels.dsp_tick = real
    assert seen["dsp"] == 20  # (standing ticks: the wrapper, every one)
    assert ctl2._dsp_entry[0] is counted and ctl2._dsp_entry[1] is counted
