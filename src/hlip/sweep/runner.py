"""The case-runner seam of a sweep: one resolved config in, one summary dict out.

A sweep knows nothing of walking: it resolves configs, hands each to a :class:`CaseRunner` in a
worker (a process of the local pool or a Ray task) and records what comes back. A runner says which
config tree it takes (``config_type``, ``default_config()``), which summary keys it produces
(``summary_keys``, for validating a spec's ``keep``) and how a summary is judged (``status``).

:class:`WalkRunner` (the default, ``runner = "walk"`` in a spec) runs
:func:`hlip.sim.walk.run_walk` on a :class:`~hlip.sim.walk.WalkConfig`. Its verdict per case:

- ``"fall"``: the walk fell (:meth:`~hlip.sim.log.WalkLog.fell`: pelvis below
  :data:`~hlip.sim.walk.FALL_HEIGHT_M` or the run ended early);
- ``"miss"``: it stayed up but the final velocity (:meth:`~hlip.sim.log.WalkLog.final_velocity`,
  last 2 s, whole strides) is off the command by more than ``max(abs_tol_m_s, rel_tol * |command|)``
  on an axis (defaults 0.05 m/s and 15 %, the tolerance of the envelope study, issue 9), or the
  torques were saturated (:meth:`~hlip.sim.log.WalkLog.saturation_fraction`: a joint at >= 99 % of
  its limit) on ``max_saturation_fraction`` (1 %, issue 9) of the ticks or more;
- ``"pass"`` otherwise.

The sweep adds ``"error"`` (the runner raised) and ``"timeout"`` (the case ran past its limit).
"""

from __future__ import annotations

import importlib
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from hlip.errors import InvalidParameter

__all__ = ["RUNNERS", "STATUSES", "CaseRunner", "WalkRunner", "get_runner"]

STATUSES = ("pass", "miss", "fall", "error", "timeout")


class CaseRunner(Protocol):
    """What a sweep needs of a runner (a picklable object: it travels to the workers)."""

    @property
    def config_type(self) -> type:
        """The dataclass of the config tree a case is (its root)."""
        ...

    @property
    def summary_keys(self) -> tuple[str, ...]:
        """Every key of the summary dict (the valid choices of a spec's ``keep``)."""
        ...

    @property
    def default_keep(self) -> tuple[str, ...]:
        """The summary keys recorded when a spec names no ``keep``."""
        ...

    def default_config(self) -> Any:
        """The tree a spec's ``[base]`` table updates."""
        ...

    def __call__(self, config: Any) -> dict[str, Any]:
        """Run one case; the summary (JSON-able) of the run."""
        ...

    def status(self, summary: Mapping[str, Any]) -> str:
        """The verdict of a summary: ``"pass"``, ``"miss"`` or ``"fall"``."""
        ...


_WALK_KEYS = (
    "composition",
    "command",
    "fell",
    "duration_s",
    "final_velocity",
    "velocity_error",
    "within_tolerance",
    "n_steps",
    "max_torque_ratio",
    "controller_ms",
    "realtime_factor",
    "pelvis_height_min",
    "qp_failures",
    "placement_error_rms",
    "clf_active_fraction",
    "saturation_fraction",
)


@dataclass(frozen=True)
class WalkRunner:
    """One :func:`~hlip.sim.walk.run_walk` per case, judged by fall and velocity tolerance.

    Attributes:
        abs_tol_m_s: Absolute velocity tolerance per axis [m/s].
        rel_tol: Relative tolerance per axis (fraction of the commanded component's magnitude).
        max_saturation_fraction: A walk whose torques were saturated on this fraction of the ticks
            or more is a miss [-].
    """

    abs_tol_m_s: float = 0.05
    rel_tol: float = 0.15
    max_saturation_fraction: float = 0.01

    def __post_init__(self) -> None:
        if not self.abs_tol_m_s >= 0:
            raise InvalidParameter("abs_tol_m_s", self.abs_tol_m_s, "a number >= 0")
        if not self.rel_tol >= 0:
            raise InvalidParameter("rel_tol", self.rel_tol, "a number >= 0")
        if not 0 < self.max_saturation_fraction <= 1:
            raise InvalidParameter(
                "max_saturation_fraction", self.max_saturation_fraction, "a number in (0, 1]"
            )

    @property
    def config_type(self) -> type:
        from hlip.sim.walk import WalkConfig

        return WalkConfig

    @property
    def summary_keys(self) -> tuple[str, ...]:
        return _WALK_KEYS

    @property
    def default_keep(self) -> tuple[str, ...]:
        return _WALK_KEYS

    def default_config(self) -> Any:
        return self.config_type()

    def __call__(self, config: Any) -> dict[str, Any]:
        from hlip.sim.walk import run_walk

        summary = run_walk(config).summary()
        summary.pop("steps", None)
        command, final = summary["command"], summary["final_velocity"]
        error = [float(f - c) for f, c in zip(final, command, strict=True)]
        summary["velocity_error"] = error
        summary["within_tolerance"] = all(
            abs(e) <= max(self.abs_tol_m_s, self.rel_tol * abs(c))
            for e, c in zip(error, command, strict=True)
        )
        return summary

    def status(self, summary: Mapping[str, Any]) -> str:
        if summary.get("fell"):
            return "fall"
        saturated = float(summary.get("saturation_fraction", 0.0)) >= self.max_saturation_fraction
        return "pass" if summary.get("within_tolerance") and not saturated else "miss"


RUNNERS: dict[str, CaseRunner] = {"walk": WalkRunner()}


_VALID_RUNNER = "one of " + ", ".join(repr(n) for n in RUNNERS) + " or 'package.module:NAME' of a CaseRunner"


def get_runner(name: str) -> CaseRunner:
    """The runner a spec's ``runner`` key names: a registered name (:data:`RUNNERS`) or
    ``"package.module:NAME"``, an importable :class:`CaseRunner` object (its module must also be
    importable in the workers)."""
    if not isinstance(name, str):
        raise InvalidParameter("runner", name, _VALID_RUNNER)
    if name in RUNNERS:
        return RUNNERS[name]
    module_name, sep, attr = name.partition(":")
    if not sep or not module_name or not attr:
        raise InvalidParameter("runner", name, _VALID_RUNNER)
    try:
        runner = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        raise InvalidParameter("runner", name, f"{_VALID_RUNNER} ({type(exc).__name__}: {exc})") from None
    missing = [
        a
        for a in ("config_type", "summary_keys", "default_keep", "default_config", "status")
        if not hasattr(runner, a)
    ]
    if missing or not callable(runner):
        raise InvalidParameter("runner", name, f"a CaseRunner (missing: {', '.join(missing) or '__call__'})")
    return typing.cast(CaseRunner, runner)
