"""Runs too short for their averaging windows warn on stderr and carry a ``warnings`` list in the
JSON (``hlip aslip walk``, ``hlip cassie walk``)."""

from __future__ import annotations

import inspect
import json

import pytest

from hlip.apps.cassie_outputs import FINAL_WINDOW_S
from hlip.apps.cassie_outputs import window_warnings as cassie_window_warnings
from hlip.aslip.sim import StepRecord
from hlip.aslip.walking import DEFAULT_RAMP, DEFAULT_T_COMMAND, get_gait, window_warnings
from hlip.cli import main
from hlip.robots.cassie.leg_spring import cassie_aslip_params
from hlip.sim.walk import WalkConfig, WalkLog


def _step(t: float) -> StepRecord:
    return StepRecord(0, t, 0.32, 0.08, 0.2, 0.5, 0, 0.05, 0.5, 800.0)


def test_aslip_window_must_follow_the_ramp() -> None:
    gait, _ = get_gait(cassie_aslip_params())
    t_full = DEFAULT_T_COMMAND + 0.5 / DEFAULT_RAMP
    period = gait.t_ssp + gait.t_dsp
    settled = [_step(t_full + k * period) for k in range(8)]
    assert window_warnings(gait, 0.5, settled, 6) == ()
    mixed = [_step(t_full - 0.05), *settled[:5]]  # one of the last 6 began during the ramp
    (w,) = window_warnings(gait, 0.5, mixed, 6)
    assert "only 5 of 6" in w and f"t = {t_full:.2f} s" in w
    (w,) = window_warnings(gait, 0.5, settled[:2], 6)  # fewer steps than the window
    assert "only 2 of 2" in w


def test_aslip_walk_too_short_warns(capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's ``hlip aslip walk --velocity 0.5 --duration 3`` (a -98 % "converged" error)."""
    code = main(["aslip", "walk", "--velocity", "0.5", "--duration", "3", "--json"])
    out, err = capsys.readouterr()
    assert code == 0
    doc = json.loads(out)
    assert len(doc["warnings"]) == 1 and "too short" in doc["warnings"][0]
    assert f"hlip: warning: {doc['warnings'][0]}" in err


def test_cassie_window_must_follow_the_ramp() -> None:
    (w,) = cassie_window_warnings(WalkConfig(velocity=(0.2, 0.0), duration=5.0))
    assert "command ramps until t = 4.5 s" in w and "--duration >= 6.5 s" in w
    assert cassie_window_warnings(WalkConfig(velocity=(0.2, 0.0), duration=6.5)) == ()
    assert cassie_window_warnings(WalkConfig(velocity=(0.0, 0.0), duration=2.0)) == ()
    default = inspect.signature(WalkLog.final_velocity).parameters["window_s"].default
    assert default == FINAL_WINDOW_S
