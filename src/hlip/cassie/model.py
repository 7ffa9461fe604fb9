"""Loading the Cassie model through mujoco-menagerie (``MENAGERIE_ROOT`` honoured) or from a path."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco

from hlip.cassie.constants import MENAGERIE_NAME
from hlip.errors import ModelLoadError

__all__ = ["load_model"]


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
