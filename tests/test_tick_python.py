"""The tick's Python around the compiled calls (issue 12, tenth round): the per-tick shortcuts give
what they replace. The touchdown test on the rows read once (``_swing_touched_down``) is the rule
``_touchdown`` on every SSP tick of a walk, for the flat-ground rule and the contact estimate; the
torques and forces of a solved tick are views of that tick's own solution, which no later tick
changes; the step rate's onset (``StepPlanner.rate_onset_s``) is where ``desired_step_rates``
stops being (0, 0)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from hlip.domain import Domain
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController
from hlip.sim.backend import MujocoBackend
from hlip.sim.walk import WalkConfig, controller_config


def test_touchdown_shortcut_and_torque_views_on_a_walk() -> None:
    model = load_model()
    tree = WalkConfig(sagittal="p2", coronal="p1", velocity=(0.3, 0.1), command_time=1.2)
    cfg = dataclasses.replace(controller_config(tree), stand_time_s=0.5, sway_time_s=0.3)
    ctl = CassieController(model, cfg)
    backend = MujocoBackend(model)
    obs = backend.reset()
    rng = np.random.default_rng(5)
    kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    prev = None
    n_ssp = n_true = 0
    for i in range(int(2.4 / backend.dt_s)):
        cmd, info = ctl.step(obs)
        assert info.qp is not None and info.qp.ok
        tau, f_n, z = cmd.torques_nm, info.qp.f_n, info.qp.z
        nu = tau.shape[0]
        assert (
            tau is info.qp.tau_nm
            and np.array_equal(tau, z[:nu])
            and np.array_equal(f_n, z[nu : nu + f_n.shape[0]])
        )
        if prev is not None:  # this tick's solution is its own: nothing shared with the last one
            assert not np.shares_memory(tau, prev) and not np.shares_memory(z, prev)
        prev = z
        if i % 300 == 0:
            kept.append((tau, tau.copy(), f_n.copy()))
        if info.domain is Domain.SSP:
            s = ctl._td_state
            swing = "right" if ctl.stance is Stance.LEFT else "left"
            got, ref = ctl._swing_touched_down(), ctl._touchdown(obs, s, swing)
            assert got == ref, i
            n_ssp += 1
            n_true += got
            # the contact estimate's path (wbc.domain.touchdown_source="estimate"): the swing foot's flag
            contact = rng.random(2) < 0.5
            ctl._td_obs = dataclasses.replace(obs, foot_contact=contact)
            assert (
                ctl._swing_touched_down()
                == ctl._touchdown(ctl._td_obs, s, swing)
                == bool(contact[int(swing == "right")])
            )
        obs = backend.step(cmd.torques_nm)
    assert n_ssp > 1000 and 0 < n_true < n_ssp  # both answers of the rule were compared
    for tau, tau_copy, _ in kept:  # a kept command is not changed by later ticks
        np.testing.assert_array_equal(tau, tau_copy)


@pytest.mark.parametrize(
    ("model_kind", "coronal", "cp1_pivot"),
    list(itertools.product(("hlip", "pivot", "previous"), ("p1", "p2"), ("foot", "virtual"))),
)
def test_rate_is_zero_before_its_onset(model_kind: str, coronal: str, cp1_pivot: str) -> None:
    gp = dataclasses.replace(
        GaitParams(), step_rate_model=model_kind, cp1_pivot=cp1_pivot, touchdown_time="realised"
    )
    pl = StepPlanner(gp, "p2", coronal, (0.2, 0.1))
    rng = np.random.default_rng(1)
    for k in range(12):  # realised durations move the horizons (and so the onset) per stance
        st = Stance.LEFT if k % 2 == 0 else Stance.RIGHT
        state = (
            rng.uniform(-0.1, 0.1),
            rng.uniform(0.0, 0.4),
            rng.uniform(-0.15, 0.15),
            rng.uniform(-0.3, 0.3),
        )
        pl.record_touchdown(
            st, state, (0.2, -0.2 if st is Stance.LEFT else 0.2), (0.2, -0.2), rng.uniform(0.3, 0.36)
        )
    virtual_drift = model_kind == "pivot" and not pl.foot_pivot
    nonzero_after = 0
    for st in Stance:
        onset = pl.rate_onset_s[st]
        e0, e1 = pl.expected_ssp_s(st, 0), pl.expected_ssp_s(st, 1)
        assert onset == (-np.inf if virtual_drift else min(e0, e1))
        for t in rng.uniform(0.0, 0.45, 300):
            x, vx, y, vy = (
                rng.uniform(-0.1, 0.1),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.15, 0.15),
                rng.uniform(-0.4, 0.4),
            )
            r = pl.desired_step_rates(
                x, vx, y, vy, float(t), st, pl.desired_steps(x, vx, y, vy, float(t), st)
            )
            if t < onset:
                assert r == (0.0, 0.0)
            elif t >= max(e0, e1):
                nonzero_after += r != (0.0, 0.0)
    assert nonzero_after > 0  # past both horizons the law's rate acts
