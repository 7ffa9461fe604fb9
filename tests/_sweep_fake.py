"""A cheap case runner for the sweep tests (importable by the pool's and Ray's workers)."""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal


@dataclass(frozen=True)
class FakeConfig:
    """What a fake case does: return ``x + y`` after ``sleep_s``, or raise / fall / die / hang."""

    x: float = 0.0
    y: float = 0.0
    mode: Literal["ok", "raise", "fall", "die"] = "ok"
    sleep_s: float = 0.0


@dataclass(frozen=True)
class FakeRunner:
    @property
    def config_type(self) -> type:
        return FakeConfig

    @property
    def summary_keys(self) -> tuple[str, ...]:
        return ("value", "fell", "pid")

    @property
    def default_keep(self) -> tuple[str, ...]:
        return ("value", "fell", "pid")

    def default_config(self) -> FakeConfig:
        return FakeConfig()

    def __call__(self, config: FakeConfig) -> dict[str, Any]:
        time.sleep(config.sleep_s)
        if config.mode == "raise":
            raise RuntimeError(f"boom at x={config.x}\nsecond line")
        if config.mode == "die":
            os._exit(3)
        return {"value": config.x + config.y, "fell": config.mode == "fall", "pid": os.getpid()}

    def status(self, summary: Mapping[str, Any]) -> str:
        return "fall" if summary["fell"] else "pass"


RUNNER = FakeRunner()
