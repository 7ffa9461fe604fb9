"""Loading the Cassie model through mujoco-menagerie (``MENAGERIE_ROOT`` honoured) or from a path,
and its actuator torque limits."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.errors import ModelLoadError
from hlip.robots.cassie.spec import MENAGERIE_NAME

__all__ = ["load_model", "torque_limits_nm"]


def load_model(path: str | os.PathLike[str] | None = None) -> mujoco.MjModel:
    """The Cassie scene (robot, floor, light) as shipped, unmodified.

    Args:
        path: An MJCF file to load instead (``--model PATH``); default: the Menagerie's
            ``agility_cassie`` scene via ``mujoco_menagerie.load``, which reads ``MENAGERIE_ROOT``
            when set and downloads the model otherwise.
    """
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ModelLoadError(f"model file {str(p)!r} does not exist (pass an MJCF .xml path)")
        try:
            return mujoco.MjModel.from_xml_path(str(p))
        except ValueError as exc:
            raise ModelLoadError(f"cannot compile {str(p)!r}: {exc}") from None
    try:
        import mujoco_menagerie
    except ImportError as exc:  # pragma: no cover - a dependency of the package
        raise ModelLoadError("mujoco-menagerie is not installed: pip install mujoco-menagerie") from exc
    try:
        return mujoco_menagerie.load(MENAGERIE_NAME)
    except Exception as exc:  # the package raises its own hierarchy (download, checksum, ...)
        raise ModelLoadError(
            f"cannot load {MENAGERIE_NAME!r} via mujoco-menagerie ({exc}); set MENAGERIE_ROOT to a "
            "folder holding agility_cassie/ or pass --model PATH"
        ) from None


def torque_limits_nm(model: mujoco.MjModel) -> NDArray[np.float64]:
    """Joint-side torque limits [N m] per actuator: ``ctrlrange upper x gear``."""
    return np.abs(model.actuator_ctrlrange[:, 1] * model.actuator_gear[:, 0]).astype(float)
