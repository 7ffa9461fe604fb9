"""The forward diagonals (issue 9, item 4): the compensation with the realised touchdown horizon and
its residual on the horizon's step-to-step map (``GaitParams.model_error_map``): docs/cassie.md,
*Exact H-LIP realisation*, (e). Fast H-LIP checks, and (slow) one diagonal on Cassie."""

from __future__ import annotations

import numpy as np
import pytest

from _planner_strides import planner_strides
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


def _walk(gp: GaitParams, t_ssp: dict[Stance, float], velocity, sagittal="p1", n=80):
    """The H-LIP stepped by the planner (tests/_planner_strides.py): (mean velocity, planner)."""
    return planner_strides(gp, t_ssp, velocity, sagittal, n)


EARLY = [{Stance.LEFT: 0.35, Stance.RIGHT: 0.33}, {Stance.LEFT: 0.33, Stance.RIGHT: 0.35}]


@pytest.mark.parametrize("t_ssp", EARLY)
@pytest.mark.parametrize("sagittal", ["p1", "p2"])
def test_compensation_with_the_realised_horizon_reaches_the_diagonal(t_ssp, sagittal) -> None:
    """The compensated law on the T_SSP horizon misses (0.6, 0.2) by 0.05-0.06 m/s in both axes
    (measured e.g. (0.548, 0.141)); on the realised horizon it is within 0.02 m/s (0.615, 0.205)."""
    cmd = np.array([0.6, 0.2])
    v_nom, _ = _walk(GaitParams(model_error="w", touchdown_time="nominal"), t_ssp, cmd, sagittal)
    v_real, _ = _walk(GaitParams(model_error="w", touchdown_time="realised"), t_ssp, cmd, sagittal)
    assert np.abs(v_nom - cmd).max() > 0.04, v_nom
    assert np.abs(v_real - cmd).max() < 0.02, v_real


def test_residual_on_the_horizon_map_is_zero_on_the_hlip() -> None:
    """With the SSP lasting the law's horizon the H-LIP has no residual on the horizon's map (w = 0 to
    rounding, whatever the state); on the T_SSP map the same steps leave a residual of several cm."""
    t_ssp = EARLY[0]
    gp = GaitParams(model_error="w", touchdown_time="realised", model_error_map="horizon")
    # 20 steps: the horizon's window (5 SSPs per stance) is full by step 10, the residual window
    # (3 per stance) then holds only residuals on the horizon's map
    _, p = _walk(gp, t_ssp, (0.6, 0.2), n=20)
    w = p.model_error()
    assert np.abs(w["w_left"]).max() < 1e-9 and np.abs(w["w_right"]).max() < 1e-9, w
    _, p_nom = _walk(
        GaitParams(model_error="w", touchdown_time="realised", model_error_map="nominal"),
        t_ssp,
        (0.6, 0.2),
        n=12,
    )
    assert np.abs(p_nom.model_error()["w_right"]).max() > 0.01, p_nom.model_error()


def test_bad_model_error_map_is_refused() -> None:
    with pytest.raises(ValueError, match="model_error_map"):
        StepPlanner(GaitParams(model_error_map="x"), "p1", "p2", (0.0, 0.0))  # type: ignore[arg-type]


def _within(v: float, cmd: float) -> bool:
    """The envelope's tolerance per axis: max(0.05 m/s, 15 %)."""
    return abs(v - cmd) <= max(0.05, 0.15 * abs(cmd))


@pytest.mark.slow
@pytest.mark.parametrize(("sagittal", "coronal"), [("p1", "p2"), ("p2", "p1")])
def test_forward_diagonal_on_cassie_with_the_realised_horizon(sagittal, coronal) -> None:
    """(0.6, 0.2) with ``touchdown_time="realised"`` (the compensation's residual on the horizon map,
    the default ``model_error_map``), last 2 s: sP1-cP2 (0.609, 0.213) and sP2-cP1 (0.601, 0.243)
    measured with ProxQP (before: (0.506, 0.094) and (0.461, 0.065) with the T_SSP horizon; the
    realised horizon with the residual on the T_SSP map: sP2-cP1 (0.573, 0.716), the estimate loop
    diverging). sP2-cP1 with the active-set solver was (0.497, 0.417) with fixed-length legs, (0.608,
    0.198), placement 0.28 / 0.21 cm, with the level hip (``leg_target="height"``, docs/cassie.md
    *Speed*)."""
    from hlip.config import set_dotted
    from hlip.sim.walk import WalkConfig, run_walk

    cfg = WalkConfig(sagittal=sagittal, coronal=coronal, velocity=(0.6, 0.2))  # type: ignore[arg-type]
    cfg = set_dotted(cfg, "planner.gait.touchdown_time", "realised")
    log = run_walk(cfg)
    assert not log.fell()
    vx, vy = log.final_velocity(2.0)
    assert _within(vx, 0.6) and _within(vy, 0.2), (vx, vy)
    p = log.summary()["placement_error_rms"]
    assert p["step_length"] <= 0.01 and p["step_width"] <= 0.01, p
