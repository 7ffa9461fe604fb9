"""The walk runner's verdict (hlip.sweep.runner.WalkRunner): tolerance per axis, falls, saturation."""

from __future__ import annotations

from typing import Any

import pytest

import hlip.sim.walk
from hlip.errors import InvalidParameter
from hlip.sweep.runner import WalkRunner, get_runner


class _FakeLog:
    def __init__(self, summary: dict[str, Any]) -> None:
        self._summary = summary

    def summary(self) -> dict[str, Any]:
        return dict(self._summary)


def _run(monkeypatch: pytest.MonkeyPatch, **summary: Any) -> tuple[dict[str, Any], str]:
    base = {"command": [0.6, 0.2], "final_velocity": [0.6, 0.2], "fell": False, "steps": []}
    base.update(summary)
    monkeypatch.setattr(hlip.sim.walk, "run_walk", lambda config: _FakeLog(base))
    runner = WalkRunner()
    out = runner(runner.default_config())
    return out, runner.status(out)


def test_tolerance_is_max_of_absolute_and_relative_per_axis(monkeypatch: pytest.MonkeyPatch) -> None:
    # vx tolerance max(0.05, 0.15 * 0.6) = 0.09; vy tolerance max(0.05, 0.03) = 0.05
    out, status = _run(monkeypatch, final_velocity=[0.6 - 0.089, 0.2 + 0.049])
    assert status == "pass" and out["velocity_error"] == pytest.approx([-0.089, 0.049])
    assert "steps" not in out
    _, status = _run(monkeypatch, final_velocity=[0.6 - 0.091, 0.2])
    assert status == "miss"
    _, status = _run(monkeypatch, final_velocity=[0.6, 0.2 + 0.051])
    assert status == "miss"


def test_fall_wins_over_tolerance(monkeypatch: pytest.MonkeyPatch) -> None:
    _, status = _run(monkeypatch, fell=True)
    assert status == "fall"


def test_saturated_torques_on_one_percent_of_ticks_is_a_miss(monkeypatch: pytest.MonkeyPatch) -> None:
    _, status = _run(monkeypatch, saturation_fraction=0.0099)
    assert status == "pass"
    _, status = _run(monkeypatch, saturation_fraction=0.01)
    assert status == "miss"


def test_the_issue_figures_are_kept_by_default() -> None:
    keep = get_runner("walk").default_keep
    for key in ("placement_error_rms", "saturation_fraction", "clf_active_fraction", "fell"):
        assert key in keep


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.5])
def test_bad_saturation_bound_is_refused(bad: float) -> None:
    with pytest.raises(InvalidParameter, match="max_saturation_fraction"):
        WalkRunner(max_saturation_fraction=bad)
