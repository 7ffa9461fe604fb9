"""Experiments: one module per paper figure or study, and the figure registry behind ``hlip figures``.

Each experiment module listed in :data:`FIGURE_MODULES` exposes ``FIGURES``, a dict mapping a figure
name (e.g. ``"fig2b"``) to a function ``make(out_dir: Path, *, quick: bool = False) -> list[Path]`` that
writes the PNG and its data (CSV or JSON) into ``out_dir`` and returns the written paths. Modules that
are not importable (a layer not installed) are skipped.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

__all__ = ["FIGURE_MODULES", "FigureMaker", "figure_registry"]

FIGURE_MODULES = (
    "hlip.experiments.hlip_figures",
    "hlip.experiments.aslip_figures",
    "hlip.experiments.cassie_figures",
    "hlip.experiments.cassie_push",
    "hlip.experiments.envelope",
)


class FigureMaker(Protocol):
    def __call__(self, out_dir: Path, *, quick: bool = False) -> list[Path]: ...


def figure_registry() -> dict[str, Callable[..., list[Path]]]:
    """All registered figures, in paper order (name -> maker)."""
    registry: dict[str, Callable[..., list[Path]]] = {}
    for name in FIGURE_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and name.startswith(exc.name):
                continue
            raise
        registry.update(module.FIGURES)
    return registry
