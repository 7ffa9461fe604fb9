"""The coronal orbit's nominal width per lateral command (``GaitParams.coronal_width_rule``, issue 9
(f) in docs/cassie.md): the orbit's narrow step keeps ``narrow_step_margin_m`` outside the
leg-crossing limit. Fast planner checks, and (slow) the lateral mirror pair (0, +-0.3) on Cassie."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


def _orbit_steps(p: StepPlanner) -> dict[Stance, float]:
    """The orbit's foot-to-foot step widths [m] per stance (virtual-to-virtual plus the offsets)."""
    return {
        s: p.coronal.orbit.stance(s).step_length + p.coronal_offset_m(s) - p.coronal_offset_m(s.other)
        for s in Stance
    }


@pytest.mark.parametrize("coronal", ["p1", "p2"])
@pytest.mark.parametrize("vy", [-0.4, -0.3, -0.25, -0.2, 0.0, 0.1, 0.2, 0.3, 0.4])
def test_narrow_step_keeps_the_margin(coronal, vy) -> None:
    """With the rule (the default) the orbit's narrowest step is >= min_step_width_m +
    narrow_step_margin_m (0.13 m) for every |vy| and the width is the constant 0.22 m up to |vy| =
    0.2 m/s (the seed gaits 1, 2, 4 and the diagonals are unchanged); with "constant" the narrow step
    of |vy| = 0.3 m/s sits on the 0.1 m limit."""
    gp = GaitParams(coronal_width_rule="margin")
    p = StepPlanner(gp, "p1", coronal, (0.0, vy))
    steps = _orbit_steps(p)
    narrow = min(abs(steps[Stance.LEFT]), abs(steps[Stance.RIGHT]))
    assert narrow >= gp.min_step_width_m + gp.narrow_step_margin_m - 1e-12, steps
    assert steps[Stance.LEFT] < 0.0 < steps[Stance.RIGHT]
    # the mean lateral velocity of the orbit is still the command
    assert abs(sum(steps.values()) / (2 * (gp.t_ssp_s + gp.t_dsp_s)) - vy) < 1e-9
    if abs(vy) <= 0.2:
        assert p.nominal_width_m(vy) == gp.coronal_step_width_m
    c = StepPlanner(GaitParams(coronal_width_rule="constant"), "p1", coronal, (0.0, vy))
    assert c.nominal_width_m(vy) == gp.coronal_step_width_m
    if abs(vy) == 0.3:
        assert abs(min(abs(x) for x in _orbit_steps(c).values()) - gp.min_step_width_m) < 1e-9
        assert p.nominal_width_m(vy) == pytest.approx(0.25)
    if abs(vy) == 0.25:  # gait 3
        assert p.nominal_width_m(vy) == pytest.approx(0.23)


def test_margin_is_the_default() -> None:
    gp = GaitParams()
    assert (gp.coronal_width_rule, gp.narrow_step_margin_m) == ("margin", 0.03)


def test_bad_width_rule_is_refused() -> None:
    with pytest.raises(ValueError, match="coronal_width_rule"):
        StepPlanner(GaitParams(coronal_width_rule="x"), "p1", "p2", (0.0, 0.0))  # type: ignore[arg-type]


@functools.cache
def _walk(sagittal: str, coronal: str, vy: float):
    from hlip.config import set_dotted
    from hlip.sim.walk import WalkConfig, run_walk

    cfg = WalkConfig(sagittal=sagittal, coronal=coronal, velocity=(0.0, vy))  # type: ignore[arg-type]
    cfg = set_dotted(cfg, "planner.gait.coronal_width_rule", "margin")
    cfg = set_dotted(cfg, "planner.gait.narrow_step_margin_m", 0.04)  # (the value measured with)
    # measured with the fixed-length leg targets (issue 9 (f)); with the level hip of *Speed* (the
    # default since) sP2-cP1 gives (0, +0.245) / (0, -0.280): mirrored 0.035 apart (docs/cassie.md)
    # and with the T_SSP horizon of the compensation (touchdown_time="auto", the default then)
    cfg = set_dotted(cfg, "planner.gait.touchdown_time", "auto")
    # and with the flat-ground touchdown rule (the domain switch of then; with the contact detector's
    # switch, 2-3 ms later SSPs, sP1-cP2 gives (-0.028, 0.242) / (0.004, -0.270) at these old
    # settings, and (0.007, 0.328) / (-0.005, -0.317) at the defaults: docs/estimation.md)
    cfg = set_dotted(cfg, "wbc.domain.touchdown_source", "flat-ground")
    # and truth-fed, as it was measured: this checks the width rule's mirror symmetry, a property
    # of the controller; with the noisy defaults the noise seed alone moves sP2-cP1's vx over
    # -0.14..0.06 m/s (seeds 0-8, main 067a58d), wider than the bound (docs/cassie.md, tenth round)
    cfg = set_dotted(set_dotted(cfg, "estimator.name", "truth"), "estimator.sensors.mode", "ideal")
    return run_walk(set_dotted(cfg, "planner.gait.leg_target", "length"))


@pytest.mark.slow
@pytest.mark.parametrize(("sagittal", "coronal"), [("p1", "p2"), ("p2", "p1")])
def test_lateral_0_3_and_its_mirror_walk_alike(sagittal, coronal) -> None:
    """(0, +0.3) and (0, -0.3) with the width rule (``coronal_width_rule="margin"``): no fall, vx
    within 0.03 m/s of each other and of 0, vy mirrored within 0.03 m/s (last 2 s). Measured sP1-cP2
    (0.001, 0.237) / (0.001, -0.236), sP2-cP1 (-0.017, 0.254) / (-0.015, -0.255) (truth-fed on
    the tenth round's tree: sP1-cP2 (-0.001, 0.219) / (-0.001, -0.219), sP2-cP1 (-0.006, 0.234) /
    (-0.006, -0.234)) with
    first_stance="command-side" (the left leg first for both: (0.001, -0.260) and (0.001, -0.282));
    with the constant width (the narrow step on the limit) sP1-cP2 was (-0.083, 0.242) / (0.003,
    -0.268)."""
    a, b = _walk(sagittal, coronal, 0.3), _walk(sagittal, coronal, -0.3)
    assert not a.fell() and not b.fell()
    (ax, ay), (bx, by) = a.final_velocity(2.0), b.final_velocity(2.0)
    assert abs(ax) <= 0.03 and abs(bx) <= 0.03 and abs(ax - bx) <= 0.03, (ax, bx)
    assert abs(ay + by) <= 0.03, (ay, by)
    assert np.sign(ay) > 0 > np.sign(by)


@functools.cache
def _walk_default(sagittal: str, coronal: str, vy: float):
    from hlip.sim.walk import WalkConfig, run_walk

    return run_walk(WalkConfig(sagittal=sagittal, coronal=coronal, velocity=(0.0, vy)))  # type: ignore[arg-type]


@pytest.mark.slow
@pytest.mark.parametrize("coronal", ["p1", "p2"])
def test_sp1_lateral_0_3_walks_with_the_default_margin(coronal) -> None:
    """The defaults (the margin rule, 0.03 m): sP1 at (0, +-0.3), which missed with the constant
    width (vx -0.066 ... -0.082, the narrow step on the 0.1 m limit; docs/cassie.md (g)), is within
    max(0.05, 15 %) per axis on the last 2 s, without a sideways-forward drift (|vx| <= 0.03 m/s)
    and mirrored within 0.03 m/s. Measured cP1 (-0.005, +0.253) / (-0.006, -0.251), cP2 (+0.001,
    +0.262) / (+0.001, -0.266)."""
    a, b = _walk_default("p1", coronal, 0.3), _walk_default("p1", coronal, -0.3)
    assert not a.fell() and not b.fell()
    (ax, ay), (bx, by) = a.final_velocity(2.0), b.final_velocity(2.0)
    assert abs(ax) <= 0.03 and abs(bx) <= 0.03, (ax, bx)
    assert abs(ay - 0.3) <= 0.05 and abs(by + 0.3) <= 0.05, (ay, by)
    assert abs(ax - bx) <= 0.03 and abs(ay + by) <= 0.03, (a.final_velocity(2.0), b.final_velocity(2.0))
