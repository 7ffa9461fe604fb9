"""The compiled step law (StepPlanner.desired_steps_into, hlip.planner.step_law) against the Python
reference StepPlanner.desired_steps, bit for bit: on synthetic states over the SSP and past its
horizons, both stances, the four orbit pairs and the coronal options, before and after model-error
touchdowns (the table follows the velocity, the corrections and the realised horizons), and on the
states the closed-loop controller actually feeds it (recorded over a walk)."""

from __future__ import annotations

import numpy as np
import pytest

from _touchdown_samples import random_touchdown
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


def _assert_agree(pl: StepPlanner, rng: np.random.Generator, n: int = 200) -> int:
    out = np.empty(2)
    clamped = 0
    for _ in range(n):
        st = Stance.LEFT if rng.random() < 0.5 else Stance.RIGHT
        sgn = 1.0 if st is Stance.LEFT else -1.0
        x, vx = rng.normal(0.0, 0.08), rng.normal(0.2, 0.3)
        y, vy = sgn * rng.normal(-0.08, 0.06), rng.normal(0.0, 0.3)
        t = rng.uniform(0.0, 0.45)  # past T_SSP = 0.35 s too
        ref = pl.desired_steps(x, vx, y, vy, t, st)
        pl.desired_steps_into(out, x, vx, y, vy, t, st)
        assert (float(out[0]), float(out[1])) == ref, (x, vx, y, vy, t, st)
        clamped += abs(abs(ref[1]) - pl.gp.min_step_width_m) < 1e-15
    return clamped


def _touchdowns(pl: StepPlanner, rng: np.random.Generator, k: int) -> None:
    st = Stance.LEFT
    for _ in range(k):
        state, step, realised = random_touchdown(rng, st)
        pl.record_touchdown(st, state, step, realised, rng.uniform(0.32, 0.37))
        st = st.other


@pytest.mark.parametrize("sagittal", ["p1", "p2"])
@pytest.mark.parametrize("coronal", ["p1", "p2"])
@pytest.mark.parametrize(
    "options",
    [
        {},
        {"cp1_pivot": "virtual"},
        {"cp1_mode": "offset-step"},
        {"cp1_predict_about_foot": True, "cp1_pivot": "virtual"},
        {"touchdown_time": "realised", "model_error_map": "horizon"},
        {"model_error": "off", "coronal_width_rule": "margin"},
        {"touchdown_time": "sagittal", "model_error": "w"},
    ],
)
def test_compiled_step_law_is_the_reference_bit_for_bit(sagittal, coronal, options):
    rng = np.random.default_rng(12)
    pl = StepPlanner(GaitParams(**options), sagittal, coronal, (0.0, 0.0))
    clamped = _assert_agree(pl, rng)
    for v in ((0.3, -0.25), (-0.25, 0.3)):
        pl.set_velocity(v)
        clamped += _assert_agree(pl, rng)
        _touchdowns(pl, rng, 9)  # fills the estimate's windows and the realised horizons
        clamped += _assert_agree(pl, rng)
    pl.set_command("p2" if sagittal == "p1" else "p1", coronal, (0.1, 0.1))
    clamped += _assert_agree(pl, rng)
    pl.reset_model_error()
    clamped += _assert_agree(pl, rng)
    assert clamped > 0  # the leg-crossing clamp was exercised


def test_the_table_follows_the_estimate():
    """A touchdown changes the correction; the compiled law moves with it (not a stale table)."""
    pl = StepPlanner(GaitParams(), "p2", "p2", (0.2, 0.0))
    out0, out1 = np.empty(2), np.empty(2)
    pl.desired_steps_into(out0, 0.02, 0.2, -0.05, 0.1, 0.1, Stance.LEFT)
    _touchdowns(pl, np.random.default_rng(3), 8)
    pl.desired_steps_into(out1, 0.02, 0.2, -0.05, 0.1, 0.1, Stance.LEFT)
    assert abs(out1[0] - out0[0]) > 1e-6
    assert (float(out1[0]), float(out1[1])) == pl.desired_steps(0.02, 0.2, -0.05, 0.1, 0.1, Stance.LEFT)


@pytest.mark.slow
@pytest.mark.parametrize("gait", [("p2", "p1", (0.0, 0.2)), ("p1", "p1", (0.25, -0.15))])
def test_compiled_step_law_on_recorded_closed_loop_states(gait):
    """Every step-law evaluation of a closed-loop walk (the controller evaluates the law inside
    its compiled SSP scalars, :func:`hlip.robots.cassie.ssp_setup.ssp_scalars`, on its H-LIP
    state): the reference ``desired_steps`` on the same state and planner gives the same floats,
    and that state is ``_hlip_state``'s."""
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController
    from hlip.sim.backend import MujocoBackend
    from hlip.sim.walk import WalkConfig, controller_config

    sag, cor, v = gait
    model = load_model()
    backend = MujocoBackend(model)
    obs = backend.reset()
    ctl = CassieController(
        model, controller_config(WalkConfig(sagittal=sag, coronal=cor, velocity=v, command_time=1.5))
    )
    pl = ctl.planner
    scalars = ctl._ssp_scalars
    seen: list[tuple[tuple[float, float], tuple[float, float], bool]] = []

    def checked(tab, ts, start, t_meas, plan_due, rate_zero, side):
        r = scalars(tab, ts, start, t_meas, plan_due, rate_zero, side)
        if plan_due:
            x, vx, y, vy = ctl._hlip_now.tolist()
            state = (x, vx, y, vy)
            ref = pl.desired_steps(x, vx, y, vy, ts, ctl.stance)
            seen.append(
                (
                    (float(ctl._plan_arr[0]), float(ctl._plan_arr[1])),
                    ref,
                    state == ctl._hlip_state(ctl.kin._state),
                )
            )
        return r

    ctl._ssp_scalars = checked
    for _ in range(round(3.5 / model.opt.timestep)):
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
    assert len(seen) > 500
    assert all(a == b and same for a, b, same in seen)


def test_a_law_the_kernel_does_not_know_runs_the_reference():
    """A subclass with its own desired_steps (a new law) gets it through desired_steps_into."""

    class Shifted(StepPlanner):
        def desired_steps(self, x_m, vx_m_s, y_m, vy_m_s, t_in_ssp_s, stance):
            lx, ly = super().desired_steps(x_m, vx_m_s, y_m, vy_m_s, t_in_ssp_s, stance)
            return lx + 0.01, ly

    pl = Shifted(GaitParams(), "p2", "p2", (0.2, 0.0))
    out = np.empty(2)
    pl.desired_steps_into(out, 0.02, 0.2, -0.05, 0.1, 0.1, Stance.LEFT)
    assert (float(out[0]), float(out[1])) == pl.desired_steps(0.02, 0.2, -0.05, 0.1, 0.1, Stance.LEFT)
    assert float(out[0]) == StepPlanner.desired_steps(pl, 0.02, 0.2, -0.05, 0.1, 0.1, Stance.LEFT)[0] + 0.01
