"""The lift-off's compiled bookkeeping (hlip.robots.cassie.switch_kernels.liftoff, the controller's
default where numpy's BLAS is found) against the controller's Python (``_leg_length_m``,
``_late_drift_close``, the foot height and step vector), tolerance 0: two controllers in lockstep
on the same observations of closed-loop walks, the legs, the swing height, the step vector, the
late drift's rates and windows and the torques compared on every tick; and the squared leg length
by numpy's ddot against ``d @ d`` on random vectors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hlip.planner.compensation_kernel import numpy_blas, numpy_blas_routine
from hlip.robots.cassie import load_model, ssp_setup, switch_kernels
from hlip.robots.cassie.controller import CassieController
from hlip.sim.backend import MujocoBackend
from hlip.sim.walk import WalkConfig, controller_config

pytestmark = pytest.mark.skipif(numpy_blas() is None, reason="numpy's bundled OpenBLAS not found")


def _same(a, b) -> bool:
    return np.asarray(a, dtype=float).tobytes() == np.asarray(b, dtype=float).tobytes()


def test_leg_length_is_numpys():
    rows = np.zeros(switch_kernels.N_ROWS, dtype=np.int64)
    rows[:6] = [0, 1, 2, 3, 4, 5]
    rows[switch_kernels.ROW_DOT] = _ddot()
    rows[switch_kernels.ROW_N], rows[switch_kernels.ROW_INC] = 3, 1
    rng = np.random.default_rng(4)
    d = np.zeros(3)
    plain = 0
    for _ in range(3000):
        P = rng.normal(size=(6, 3)) * 10.0 ** rng.uniform(-2, 1, (6, 1))
        for side in (0, 1):
            got = switch_kernels._leg(P, rows, side, d)
            v = 0.5 * (P[3 * side] + P[3 * side + 1]) - P[3 * side + 2]
            assert got == math.sqrt(float(v @ v))
            plain += math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) != got
    # where numpy's OpenBLAS ddot fuses the multiply-adds (Haswell's kernel) the plain formula differs
    # in a few % of these; where it does not (an AMD EPYC VM) in none: printed, not asserted
    print(f"leg lengths where the plain formula differs from numpy's ddot: {plain} of 6000")


def _ddot() -> int:
    ddot = numpy_blas_routine("ddot")
    assert ddot
    return ddot


@pytest.mark.parametrize(
    ("sagittal", "coronal", "velocity", "history"),
    [("p1", "p2", (0.5, 0.0), 3), ("p2", "p1", (0.2, 0.1), 2), ("p1", "p1", (0.3, -0.15), 1)],
)
def test_compiled_liftoff_is_the_python_bit_for_bit(sagittal, coronal, velocity, history):
    model = load_model()
    tree = WalkConfig(sagittal=sagittal, coronal=coronal, velocity=velocity, command_time=0.5)
    cfg = controller_config(tree)
    gait = dataclasses.replace(cfg.planner.gait, late_drift_history=history)
    cfg = dataclasses.replace(cfg, planner=dataclasses.replace(cfg.planner, gait=gait))
    fast = CassieController(model, cfg)
    ref = CassieController(model, cfg)
    assert fast._liftoff_rows is not None
    ref._liftoff_rows = None  # the Python path
    backend = MujocoBackend(model)
    obs = backend.reset()
    liftoffs = 0
    for i in range(int(5.0 / backend.dt_s)):
        ca, ia = fast.step(obs)
        cb, ib = ref.step(obs)
        assert _same(ca.torques_nm, cb.torques_nm), i
        assert ia.step_event == ib.step_event, i
        for f in ("swing_start_m", "stance_start_m", "swing_z0"):
            a, b = getattr(fast, f), getattr(ref, f)
            assert _same(a, b) and type(a) is type(b), (i, f)
        for f in ("step0", "_drift", "_plan_rate"):
            assert _same(getattr(fast, f), getattr(ref, f)), (i, f)
        liftoffs += ia.step_event is not None
        obs = backend.step(ca.torques_nm)
    assert liftoffs >= 8
    r = ssp_setup.DR_RATE
    assert np.any(fast._drift[r : r + 4] != 0.0)  # the late drift's rates were closed and used
    for st in (0, 1):
        n, head = fast._late_hist_n[st], fast._late_hist_n[2 + st]
        slots = fast._late_hist.reshape(2, -1, 2)[st]
        rows = [slots[(head + k) % slots.shape[0]].tolist() for k in range(n)]
        assert rows == list(ref._drift_hist[st])
