"""Headless rendering: frames have the requested size and show the robot (not a blank image)."""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np
import pytest

from hlip.sim.video import render_timelapse, write_video


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    from hlip.robots.cassie import load_model

    return load_model()


def _home_qpos(model: mujoco.MjModel, n: int) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    q = np.tile(data.qpos, (n, 1))
    q[:, 0] = np.linspace(0.0, 0.5, n)  # move the pelvis forward: the camera follows
    return q


def test_write_video_round_trip(model: mujoco.MjModel, tmp_path: Path) -> None:
    t = np.linspace(0.0, 0.2, 5)
    out = write_video(tmp_path / "v.mp4", model, t, _home_qpos(model, 5), fps=10, width=160, height=120)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    n_frames = sum(1 for _ in reader)
    assert meta["size"] == (160, 120)
    assert n_frames == 3  # 0.0, 0.1 and 0.2 s at 10 frames/s


def test_timelapse_strip_shows_robot(model: mujoco.MjModel) -> None:
    t = np.linspace(0.0, 1.0, 11)
    strip = render_timelapse(model, t, _home_qpos(model, 11), [0.0, 1.0], width=80, height=100)
    assert strip.shape == (100, 160, 3)
    # The robot is rendered: the frame is not uniform (a blank render has one colour).
    assert strip.reshape(-1, 3).std(axis=0).max() > 10.0
