"""The compensation's residual on the state the step law acts on (``model_error_state="law-input"``,
docs/cassie.md, issue 9 (f)): on an H-LIP whose SSPs end before T_SSP the law on the T_SSP horizon
with this residual reaches the orbit's steps (fast H-LIP checks; on Cassie it is not the default)."""

from __future__ import annotations

import numpy as np
import pytest

from _planner_strides import planner_strides
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner

EARLY = [{Stance.LEFT: 0.35, Stance.RIGHT: 0.33}, {Stance.LEFT: 0.37, Stance.RIGHT: 0.33}]


@pytest.mark.parametrize("t_ssp", EARLY)
@pytest.mark.parametrize("sagittal", ["p1", "p2"])
@pytest.mark.parametrize("velocity", [(0.6, 0.2), (-0.6, 0.2), (1.0, 0.0)])
def test_law_input_residual_gives_the_orbit_steps_on_the_nominal_horizon(t_ssp, sagittal, velocity) -> None:
    """With the residual on the pre-impact state the T_SSP-horizon law misses the command by > 0.04
    m/s (e.g. (0.548, 0.141) for (0.6, 0.2)); on the law's input the steps are the orbit's, so the mean
    velocity is the orbit's steps over the realised stride, the same as the realised horizon gives
    (to 1e-6 m/s)."""
    cmd = np.asarray(velocity)
    v_pre, _ = planner_strides(
        GaitParams(model_error="w", touchdown_time="nominal"), t_ssp, velocity, sagittal, 80
    )
    gp = GaitParams(model_error="w", touchdown_time="nominal", model_error_state="law-input")
    v_law, _ = planner_strides(gp, t_ssp, velocity, sagittal, 80)
    v_real, _ = planner_strides(
        GaitParams(model_error="w", touchdown_time="realised"), t_ssp, velocity, sagittal, 80
    )
    assert np.abs(v_pre - cmd).max() > 0.04, v_pre
    assert np.abs(v_law - v_real).max() < 1e-6, (v_law, v_real)
    stride = 0.4 / (0.5 * sum(t_ssp.values()) + 0.05)  # orbit steps over the realised stride
    assert np.abs(v_law - stride * cmd).max() < 1e-6, (v_law, stride * cmd)


def test_bad_model_error_state_is_refused() -> None:
    with pytest.raises(ValueError, match="model_error_state"):
        StepPlanner(GaitParams(model_error_state="x"), "p1", "p2", (0.0, 0.0))  # type: ignore[arg-type]
