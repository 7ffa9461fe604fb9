"""Offscreen rendering without a display, chosen before MuJoCo initialises OpenGL.

MuJoCo picks its OpenGL platform from ``MUJOCO_GL`` when :mod:`mujoco` is imported (``glfw`` by
default, which needs a display). :func:`choose_gl_backend` runs first in :func:`hlip.cli.main`: with
no display (``DISPLAY`` and ``WAYLAND_DISPLAY`` unset) and ``MUJOCO_GL`` unset it sets
``MUJOCO_GL`` (and PyOpenGL's ``PYOPENGL_PLATFORM``) to the first of ``egl`` and ``osmesa`` whose
library is installed; a value the user set is never changed.

:func:`check_offscreen_rendering` makes (and frees) a 16 x 16 offscreen context; commands that
render (``--video``) call it before simulating, so a machine that cannot render says so in one line
at once instead of failing after the run.
"""

from __future__ import annotations

import ctypes.util
import gc
import os
import sys
from collections.abc import MutableMapping

from hlip.errors import HLIPError, InvalidParameter

__all__ = ["BACKENDS", "VALID", "RenderingUnavailable", "check_offscreen_rendering", "choose_gl_backend"]

# MUJOCO_GL value -> the shared library it loads (ctypes.util.find_library name)
BACKENDS: dict[str, str] = {"egl": "EGL", "osmesa": "OSMesa"}
VALID = ("glfw", "egl", "osmesa")  # the values MuJoCo accepts on Linux


class RenderingUnavailable(HLIPError):
    """No offscreen OpenGL context could be made (the message says what to install or set)."""


def _has_display(environ: MutableMapping[str, str]) -> bool:
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def choose_gl_backend(environ: MutableMapping[str, str] | None = None) -> str | None:
    """Set ``MUJOCO_GL`` for a headless machine (module docstring); returns the value in effect
    (None: unset, MuJoCo's default ``glfw`` with a display)."""
    env = os.environ if environ is None else environ
    if env.get("MUJOCO_GL"):
        value = env["MUJOCO_GL"]
        if value.lower() not in VALID:
            raise InvalidParameter("MUJOCO_GL", value, "one of " + ", ".join(VALID) + " (or unset)")
        return value
    if _has_display(env):
        return None
    for backend, library in BACKENDS.items():
        if ctypes.util.find_library(library) is not None:
            env["MUJOCO_GL"] = backend
            env.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    return None


def check_offscreen_rendering() -> None:
    """Raise :class:`RenderingUnavailable` (one line) unless an offscreen context can be made."""
    backend = os.environ.get("MUJOCO_GL")
    if not backend and not _has_display(os.environ):
        raise RenderingUnavailable(
            "cannot render offscreen: no display and neither libEGL nor libOSMesa is installed "
            "(install libegl1 or libosmesa6, or set MUJOCO_GL)"
        )
    detail = ""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda _unraisable: None  # a half-made context complains in __del__
    try:
        import mujoco

        ctx = mujoco.GLContext(16, 16)
        ctx.make_current()
        ctx.free()
    except Exception as exc:  # each platform raises its own (RuntimeError, FatalError, OSError...)
        detail = " ".join(str(exc).split())[:160] or type(exc).__name__
    finally:
        gc.collect()
        sys.unraisablehook = hook
    if detail:
        raise RenderingUnavailable(
            f"cannot render offscreen with MUJOCO_GL={backend or 'glfw'} ({detail}); set MUJOCO_GL to "
            "egl or osmesa (installed: " + (", ".join(_installed()) or "neither") + ")"
        )


def _installed() -> list[str]:
    return [b for b, lib in BACKENDS.items() if ctypes.util.find_library(lib) is not None]
