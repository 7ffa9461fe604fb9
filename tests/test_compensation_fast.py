"""The model-error compensation's touchdown path (StepPlanner._corrections, the window averages on
floats, the cached horizon maps) against its numpy reference (StepPlanner._correction per stance,
np.median / np.mean, a fresh step_to_step_matrices per call), bit for bit: on synthetic touchdowns
over the orbit pairs and the compensation options, and on the touchdowns of a closed-loop walk."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from _touchdown_samples import random_touchdown
from hlip.dynamics import step_to_step_matrices
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner
from hlip.planner import step_planner as sp


class _Reference(StepPlanner):
    """The planner with the reference arithmetic: the residuals on numpy arrays, each stance's
    correction by _correction, the horizon maps computed afresh, the realised horizon by np.median."""

    def _corrections(self) -> None:
        corr, shift = {}, {}
        for st in Stance:
            corr[st] = self._correction(st)
            shift[st] = self._shift[st]
        self._corr, self._shift = corr, shift

    def record_touchdown(self, stance, state, realised_step, commanded_step, ssp_duration_s=None):
        # the numpy arithmetic of the residuals before the touchdown path went to floats
        off = self.coronal_offset_m(stance) - self.coronal_offset_m(stance.other)
        if self.gp.model_error_state == "law-input" and ssp_duration_s is not None:
            X = self.law_input(state, float(ssp_duration_s), stance)
        else:
            X = np.array([[state[0], state[1]], [self.coronal_state(state[2], stance), state[3]]])
        u = np.array([realised_step[0], realised_step[1] - off])
        uc = np.array([commanded_step[0], commanded_step[1] - off])
        last = self._last_td
        if last is not None and last[0] is stance.other:
            _, X0, u0 = last
            w = np.empty((2, 2))
            for p in range(2):
                A, B = self._map(stance, p)
                w[p] = X[p] - A @ X0[p] - B * u0[p]
            self._w[stance].append(w)
        self._d[stance].append(u - uc)
        self._last_td = (stance, X, u)  # type: ignore[assignment]
        if ssp_duration_s is not None:
            self._t_ssp[stance].append(float(ssp_duration_s))
            d = self._t_ssp[stance]
            if (self.realised_horizon or self.plane_realised(0)) and len(d) == d.maxlen:
                self._t_end[stance] = min(float(np.median(np.asarray(d))), self.params.t_ssp)
        self._corrections()
        self._refresh_law_table()

    def _map(self, stance, plane):
        t_end = self.expected_ssp_s(stance, plane)
        if self.gp.model_error_map == "nominal" or t_end == self.params.t_ssp:
            return self._A, self._B
        A, B = step_to_step_matrices(dataclasses.replace(self.params, t_ssp=t_end))
        return A, B[:, 0]


def _bits(a: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(a).ravel()]


def _assert_same(fast: StepPlanner, ref: StepPlanner) -> None:
    for st in Stance:
        assert _bits(fast.correction(st)) == _bits(ref.correction(st))
        assert _bits(fast.fixed_point_shift(st)) == _bits(ref.fixed_point_shift(st))
        assert fast._t_end[st] == ref._t_end[st]
        d = fast._t_ssp[st]
        if len(d) == d.maxlen and (fast.realised_horizon or fast.plane_realised(0)):
            assert fast._t_end[st] == min(float(np.median(np.asarray(d))), fast.params.t_ssp)
        for a, b in ((fast._w[st], ref._w[st]), (fast._d[st], ref._d[st])):
            assert [_bits(x) for x in a] == [_bits(x) for x in b]
    assert _bits(fast.law_table) == _bits(ref.law_table)


def test_float_averages_are_numpys():
    rng = np.random.default_rng(5)
    for n in range(1, 12):
        for _ in range(50):
            ws = [rng.normal(0.0, rng.choice([1e-4, 1.0, 1e3]), (2, 2)) for _ in range(n)]
            ws[0][0, 0] = -0.0 if n == 1 else ws[0][0, 0]
            from collections import deque

            win = deque(ws)
            assert sp._average(win, sp.median_floats) == _bits(np.median(np.array(ws), axis=0))
            assert sp._average(win, sp._mean) == _bits(np.mean(np.array(ws), axis=0))
    assert np.isnan(sp.median_floats([0.3, float("nan"), 0.1]))


def _touchdowns(pls: list[StepPlanner], rng: np.random.Generator, k: int) -> None:
    st = Stance.LEFT
    for _ in range(k):
        state, step, realised = random_touchdown(rng, st)
        # durations on the 0.5 ms tick, as the controller's: repeated horizons hit the map cache
        t = round(rng.uniform(0.32, 0.37) / 5e-4) * 5e-4
        for pl in pls:
            pl.record_touchdown(st, state, step, realised, t)
        _assert_same(*pls)
        st = st.other


@pytest.mark.parametrize("sagittal", ["p1", "p2"])
@pytest.mark.parametrize("coronal", ["p1", "p2"])
@pytest.mark.parametrize(
    "options",
    [
        {},
        {"model_error_average": "mean"},
        {"model_error": "w", "model_error_window": 6},
        {"model_error": "off"},
        {"cp1_pivot": "virtual"},
        {"model_error_map": "nominal"},
        {"touchdown_time": "nominal"},
        {"touchdown_time": "sagittal", "model_error_state": "law-input"},
    ],
)
def test_touchdown_path_is_the_reference_bit_for_bit(sagittal, coronal, options):
    rng = np.random.default_rng(7)
    gp = GaitParams(**options)
    pls = [StepPlanner(gp, sagittal, coronal, (0.0, 0.0)), _Reference(gp, sagittal, coronal, (0.0, 0.0))]
    _assert_same(*pls)
    for v in ((0.3, -0.25), (-0.25, 0.3)):
        for pl in pls:
            pl.set_velocity(v)
        _assert_same(*pls)
        _touchdowns(pls, rng, 14)  # fills the windows and the realised horizons
    for pl in pls:
        pl.set_command("p2" if sagittal == "p1" else "p1", coronal, (0.1, 0.1))
    _assert_same(*pls)
    _touchdowns(pls, rng, 6)
    for pl in pls:
        pl.reset_model_error()
    _assert_same(*pls)
    _touchdowns(pls, rng, 7)
    assert any(abs(float(c)) > 1e-9 for st in Stance for c in pls[0].correction(st)) or (
        options.get("model_error") == "off" and not pls[0].foot_pivot
    )


@pytest.mark.slow
def test_touchdown_path_on_a_recorded_closed_loop_walk():
    """Every touchdown of a closed-loop walk (the ramp's velocity changes included) replayed on a
    reference planner: the same corrections, shifts, horizons and law table after each."""
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController
    from hlip.sim.backend import MujocoBackend
    from hlip.sim.walk import WalkConfig, controller_config

    model = load_model()
    backend = MujocoBackend(model)
    obs = backend.reset()
    cfg = controller_config(WalkConfig(sagittal="p2", coronal="p1", velocity=(0.2, 0.1), command_time=1.5))
    ctl = CassieController(model, cfg)
    pl = ctl.planner
    ref = _Reference(pl.gp, pl.sagittal_kind, pl.coronal_kind, pl.velocity)
    fast_td, fast_sv = pl.record_touchdown, pl.set_velocity
    n = [0]

    def record(*args):
        fast_td(*args)
        ref.record_touchdown(*args)
        _assert_same(pl, ref)
        n[0] += 1

    def set_velocity(v):
        fast_sv(v)
        ref.set_velocity(v)
        _assert_same(pl, ref)

    pl.record_touchdown = record  # type: ignore[method-assign]
    pl.set_velocity = set_velocity  # type: ignore[method-assign]
    for _ in range(round(5.0 / model.opt.timestep)):
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
    assert n[0] >= 8
    assert any(abs(float(c)) > 1e-6 for st in Stance for c in pl.correction(st))
