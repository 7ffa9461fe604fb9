"""Headless rendering: MUJOCO_GL is chosen (EGL, then OSMesa) only when unset and there is no
display; a machine that cannot render says so in one line before simulating."""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hlip import headless
from hlip.errors import InvalidParameter
from hlip.headless import RenderingUnavailable, check_offscreen_rendering, choose_gl_backend

_HLIP = Path(sys.executable).with_name("hlip")
_CMD = [str(_HLIP)] if _HLIP.is_file() else [sys.executable, "-m", "hlip.cli"]


def _libs(monkeypatch: pytest.MonkeyPatch, present: set[str]) -> None:
    monkeypatch.setattr(
        ctypes.util, "find_library", lambda name: f"lib{name}.so" if name in present else None
    )


def test_egl_first_then_osmesa_when_headless(monkeypatch: pytest.MonkeyPatch) -> None:
    _libs(monkeypatch, {"EGL", "OSMesa"})
    env: dict[str, str] = {}
    assert choose_gl_backend(env) == "egl"
    assert env == {"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"}
    _libs(monkeypatch, {"OSMesa"})
    env = {}
    assert choose_gl_backend(env) == "osmesa" and env["MUJOCO_GL"] == "osmesa"
    _libs(monkeypatch, set())
    env = {}
    assert choose_gl_backend(env) is None and env == {}


def test_a_display_or_a_users_choice_is_left_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    _libs(monkeypatch, {"EGL"})
    env = {"DISPLAY": ":0"}
    assert choose_gl_backend(env) is None and env == {"DISPLAY": ":0"}
    env = {"MUJOCO_GL": "osmesa"}
    assert choose_gl_backend(env) == "osmesa" and env == {"MUJOCO_GL": "osmesa"}
    with pytest.raises(InvalidParameter, match="MUJOCO_GL = 'bogus'"):
        choose_gl_backend({"MUJOCO_GL": "bogus"})


def test_no_backend_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RenderingUnavailable, match="neither libEGL nor libOSMesa") as info:
        check_offscreen_rendering()
    assert "\n" not in str(info.value)


def _env(**kw: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    env.update(kw)
    return env


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None, reason="OSMesa is installed here")
def test_unusable_backend_fails_before_simulating(tmp_path: Path) -> None:
    video = tmp_path / "w.mp4"
    r = subprocess.run(
        [*_CMD, "cassie", "walk", "--duration", "0.2", "--video", str(video)],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(MUJOCO_GL="osmesa"),
    )
    assert r.returncode == 1, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hlip: error: cannot render offscreen"), r.stderr
    assert not video.exists()


@pytest.mark.slow
@pytest.mark.skipif(ctypes.util.find_library("EGL") is None, reason="needs libEGL")
def test_video_without_display_or_mujoco_gl(tmp_path: Path) -> None:
    """The README's ``--video`` command with neither DISPLAY nor MUJOCO_GL set writes the video."""
    video = tmp_path / "w.mp4"
    r = subprocess.run(
        [*_CMD, "cassie", "walk", "--duration", "0.2", "--video", str(video)],
        capture_output=True,
        text=True,
        timeout=600,
        env=_env(),
    )
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert video.stat().st_size > 1000
    assert headless.BACKENDS["egl"] == "EGL"
