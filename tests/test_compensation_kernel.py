"""The compiled touchdown path (hlip.planner.compensation_kernel.touchdown) against the planner's
Python path (its reference, StepPlanner with compiled_touchdown = False), tolerance 0: the
corrections, fixed-point shifts, realised horizons, rate onsets, windows and law table after every
touchdown, velocity change and reset, on synthetic sequences over the compensation's options and on
the touchdowns of a recorded closed-loop walk; and the kernel's BLAS calls against numpy's
operations on random operands."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from _touchdown_samples import random_touchdown
from hlip.dynamics import step_to_step_matrices
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner
from hlip.planner import compensation_kernel as ck

pytestmark = pytest.mark.skipif(ck.numpy_blas() is None, reason="numpy's bundled OpenBLAS not found")


class _PythonPath(StepPlanner):
    compiled_touchdown = False


def _bits(a) -> list[float]:
    return [float(x) for x in np.asarray(a, dtype=float).ravel()]


def _same_float(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1.0, a) == math.copysign(1.0, b))


def _same(a, b) -> bool:
    """The same float64 values bit for bit (the sign of zero included)."""
    return np.asarray(a, dtype=float).tobytes() == np.asarray(b, dtype=float).tobytes()


def _assert_same(fast: StepPlanner, ref: StepPlanner) -> None:
    assert fast.touchdown_compiled and not ref.touchdown_compiled
    for st in Stance:
        for a, b in (
            (fast.correction(st), ref.correction(st)),
            (fast.fixed_point_shift(st), ref.fixed_point_shift(st)),
        ):
            assert _same(a, b), (st, a, b)
        assert fast._t_end[st] == ref._t_end[st] and type(fast._t_end[st]) is float
        assert fast.rate_onset_s[st] == ref.rate_onset_s[st]
        for a, b in ((fast._w[st], ref._w[st]), (fast._d[st], ref._d[st])):
            assert a.maxlen == b.maxlen
            assert len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
        assert (
            _same(list(fast._t_ssp[st]), list(ref._t_ssp[st]))
            and fast._t_ssp[st].maxlen == ref._t_ssp[st].maxlen
        )
    assert _same(fast.law_table, ref.law_table)
    assert fast.model_error() == ref.model_error()


def _touchdowns(pls: list[StepPlanner], rng: np.random.Generator, k: int, st: Stance = Stance.LEFT) -> Stance:
    for i in range(k):
        state, step, realised = random_touchdown(rng, st)
        # durations on the 0.5 ms tick (repeated horizons hit the map table), some off it (new
        # horizons: the table fills and is cleared), some past T_SSP, one missing now and then
        t: float | None = round(rng.uniform(0.32, 0.37) / 5e-4) * 5e-4
        if i % 3 == 1:
            t = rng.uniform(0.30, 0.38)
        if i % 11 == 7:
            t = None
        for pl in pls:
            pl.record_touchdown(st, state, step, realised, t)
        _assert_same(*pls)
        if i % 9 == 4:  # the same stance twice (a missed switch): no residual
            continue
        st = st.other
    return st


OPTIONS = [
    {},
    {"model_error": "w"},
    {"model_error_average": "mean"},
    {"model_error": "w", "model_error_average": "mean", "model_error_window": 6},
    {"model_error_window": 1},
    {"model_error_window": 4, "touchdown_window": 2},
    {"model_error": "off"},
    {"model_error": "off", "touchdown_window_off": 4},
    {"cp1_pivot": "virtual"},
    {"cp1_pivot": "virtual", "step_rate_model": "pivot"},
    {"model_error_map": "nominal"},
    {"touchdown_time": "nominal"},
    {"touchdown_time": "sagittal", "model_error_state": "law-input"},
    {"model_error_state": "law-input", "model_error_average": "mean"},
    {"cp1_mode": "offset-step"},
    {"cp1_predict_about_foot": True, "cp1_pivot": "virtual"},
]


@pytest.mark.parametrize("sagittal", ["p1", "p2"])
@pytest.mark.parametrize("coronal", ["p1", "p2"])
@pytest.mark.parametrize("options", OPTIONS)
def test_compiled_touchdown_is_the_python_path_bit_for_bit(sagittal, coronal, options):
    rng = np.random.default_rng(11)
    gp = GaitParams(**options)
    pls = [StepPlanner(gp, sagittal, coronal, (0.0, 0.0)), _PythonPath(gp, sagittal, coronal, (0.0, 0.0))]
    _assert_same(*pls)
    st = Stance.LEFT
    for v in ((0.3, -0.25), (-0.25, 0.3), (0.5, 0.0)):
        for pl in pls:
            pl.set_velocity(v)
        _assert_same(*pls)
        st = _touchdowns(pls, rng, 25, st)  # fills the windows and rolls them over
    for pl in pls:
        pl.set_command("p2" if sagittal == "p1" else "p1", coronal, (0.1, 0.1))
    _assert_same(*pls)
    st = _touchdowns(pls, rng, 6, st)
    for pl in pls:
        pl.reset_model_error()
    _assert_same(*pls)
    _touchdowns(pls, rng, 30, st)
    estimated = options.get("model_error") != "off" and options.get("model_error_window", 3) >= 2
    if estimated or pls[0].foot_pivot:  # (the estimate needs two residuals per stance)
        assert any(abs(c) > 1e-9 for st in Stance for c in _bits(pls[0].correction(st)))


def test_the_kernels_blas_calls_are_numpys():
    """A @ x (2x2 @ 2) and a 2-vector dot by the kernel's calls of numpy's OpenBLAS: numpy's floats
    on random operands of mixed scales (plain floats differ in ~25 % of the dots where numpy's
    OpenBLAS picks a kernel that fuses the multiply-adds, e.g. Haswell's, and in none where it picks
    one that does not, as on an AMD EPYC VM: the count is printed, not asserted)."""
    pl = StepPlanner(GaitParams(), "p1", "p2", (0.0, 0.0))
    c = pl._ck
    assert c is not None
    td, ti, mp = c.td, c.ti, c.mp
    rng = np.random.default_rng(3)
    plain = 0
    for _ in range(3000):
        A = rng.normal(size=(2, 2)) * 10.0 ** rng.uniform(-3, 3, (2, 2))
        x, y = rng.normal(size=2) * 10.0 ** rng.uniform(-3, 3, 2), rng.normal(size=2)
        mp[1, 1:5] = A.ravel()
        td[ck.TD_X0 : ck.TD_X0 + 2] = x
        ck._gemv(td, ti, mp, 1, ck.TD_X0)
        assert _same(td[ck.TD_G : ck.TD_G + 2], A @ x)
        td[ck.TD_Z : ck.TD_Z + 2] = y
        assert ck._dot(td, ti, ck.TD_X0, ck.TD_Z) == float(x @ y)
        plain += x[0] * y[0] + x[1] * y[1] != float(x @ y)
    print(f"dots where plain floats differ from numpy's: {plain} of 3000")
    # the horizon maps (StepPlanner._map's step_to_step_matrices at the horizon) by the kernel's dgemm
    for t in rng.uniform(0.2, 0.45, 500):
        ti[ck.TI_NMAPS] = 1
        td[ck.TD_MISS] = t
        lt = pl.params.lam * t
        ck._add_map(td, ti, mp, float(np.cosh(lt)), float(np.sinh(lt)))
        A, B = step_to_step_matrices(dataclasses.replace(pl.params, t_ssp=float(t)))
        assert _same(mp[1, 1:5], A.ravel()) and _same(mp[1, 5:7], B[:, 0]) and mp[1, 0] == t


def test_median_is_median_floats():
    from hlip.planner.step_planner import median_floats

    rng = np.random.default_rng(2)
    v = np.zeros(12)
    for n in range(1, 12):
        for _ in range(200):
            vals = rng.choice([-0.0, 0.0, 1.0, -1.0, 0.5], n) if rng.random() < 0.3 else rng.normal(size=n)
            v[:n] = vals
            got = ck.median_of(v, n)
            want = median_floats(list(vals))
            assert _same_float(got, want)
    v[:3] = [0.2, math.nan, 0.1]
    assert math.isnan(ck.median_of(v, 3))


@pytest.mark.slow
def test_compiled_touchdown_on_a_recorded_closed_loop_walk():
    """Every touchdown of closed-loop walks (the ramp's velocity changes included; sP2-cP1 and the
    0.5 m/s defaults) replayed on a planner on the Python path: the same state after each."""
    from hlip.robots.cassie import load_model
    from hlip.robots.cassie.controller import CassieController
    from hlip.sim.backend import MujocoBackend
    from hlip.sim.walk import WalkConfig, controller_config

    model = load_model()
    for wc in (
        WalkConfig(sagittal="p2", coronal="p1", velocity=(0.2, 0.1), command_time=1.5),
        WalkConfig(velocity=(0.5, 0.0), command_time=1.0),
    ):
        backend = MujocoBackend(model)
        obs = backend.reset()
        ctl = CassieController(model, controller_config(wc))
        pl = ctl.planner
        assert pl.touchdown_compiled
        ref = _PythonPath(pl.gp, pl.sagittal_kind, pl.coronal_kind, pl.velocity)
        fast_td, fast_sv = pl.record_touchdown, pl.set_velocity
        n = [0]

        def record(*args, fast_td=fast_td, ref=ref, pl=pl, n=n):
            fast_td(*args)
            ref.record_touchdown(*args)
            _assert_same(pl, ref)
            n[0] += 1

        def set_velocity(v, fast_sv=fast_sv, ref=ref, pl=pl):
            fast_sv(v)
            ref.set_velocity(v)
            _assert_same(pl, ref)

        pl.record_touchdown = record  # type: ignore[method-assign]
        pl.set_velocity = set_velocity  # type: ignore[method-assign]
        n[0] = 0
        for _ in range(round(5.0 / model.opt.timestep)):
            cmd, _ = ctl.step(obs)
            obs = backend.step(cmd.torques_nm)
        assert n[0] >= 8
        assert any(abs(float(c)) > 1e-6 for st in Stance for c in pl.correction(st))


def test_a_copy_and_a_pickle_go_on_as_the_original():
    """A deep copy and a pickled copy of a compiled planner hold their own arrays (the views and
    the BLAS addresses rebound): they go on as the Python path does, and the original too."""
    import copy
    import pickle

    gp = GaitParams()
    pl = StepPlanner(gp, "p1", "p1", (0.2, 0.1))
    ref = _PythonPath(gp, "p1", "p1", (0.2, 0.1))
    st = _touchdowns([pl, ref], np.random.default_rng(5), 12)
    for twin in (copy.deepcopy(pl), pickle.loads(pickle.dumps(pl))):
        assert twin._ck is not None and twin._ck.td is not pl._ck.td
        _touchdowns([twin, copy.deepcopy(ref)], np.random.default_rng(6), 12, st)
    _touchdowns([pl, ref], np.random.default_rng(6), 12, st)


def test_the_planner_calls_the_kernels_compiled_entry():
    """The compiled planner calls :func:`compensation_kernel.touchdown` through numba's compiled
    function of its signature (``hlip.numba_entry.entry_point``, the stance its one integer
    argument), not through the dispatcher: an integer in another position would make the rule
    fall back to the dispatcher without a sign."""
    pl = StepPlanner(GaitParams(), "p1", "p2", (0.0, 0.0))
    if not pl.touchdown_compiled:
        pytest.skip("numpy's bundled OpenBLAS not found: the Python path")
    c = pl._ck
    assert c is not None and c.call is not ck.touchdown and callable(c.call)
