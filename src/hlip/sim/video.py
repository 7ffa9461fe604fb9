"""Headless rendering of logged MuJoCo trajectories: MP4 videos and time-lapse strips.

Rendering runs offscreen (without a display the CLI picks EGL, else OSMesa: :mod:`hlip.headless`;
on CPU-only machines Mesa renders a frame in a few tenths of a second, so videos are rendered after
the simulation from the logged ``qpos``, never inside the control loop).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.errors import InvalidParameter

__all__ = ["render_frames", "render_timelapse", "write_video"]

Progress = Callable[[int, int], None]


def _tracking_camera(distance: float, azimuth: float, elevation: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance = distance
    cam.azimuth = azimuth
    cam.elevation = elevation
    return cam


def render_frames(
    model: mujoco.MjModel,
    qpos: NDArray[np.float64],
    *,
    width: int = 480,
    height: int = 360,
    distance: float = 3.0,
    azimuth: float = 90.0,
    elevation: float = -15.0,
    track_body: int = 1,
    lookat: Sequence[float] | None = None,
    progress: Progress | None = None,
) -> list[NDArray[np.uint8]]:
    """Render one RGB frame per row of ``qpos`` (shape (N, nq)) with a camera following ``track_body``.

    The camera looks at the tracked body's position at a fixed ``distance`` [m], ``azimuth`` and
    ``elevation`` [deg] (azimuth 90 looks along +y, from the robot's right side). With ``lookat``
    (x, y, z) [m] the camera is fixed and looks at that world point instead (the robot moves through
    the frame).
    """
    q = np.atleast_2d(np.asarray(qpos, float))
    if q.shape[1] != model.nq:
        raise InvalidParameter("qpos columns", q.shape[1], f"model.nq = {model.nq}")
    data = mujoco.MjData(model)
    cam = _tracking_camera(distance, azimuth, elevation)
    frames: list[NDArray[np.uint8]] = []
    with mujoco.Renderer(model, height, width) as renderer:
        for i, row in enumerate(q):
            data.qpos[:] = row
            mujoco.mj_kinematics(model, data)
            if lookat is not None:
                cam.lookat[:] = lookat
            else:
                cam.lookat[:] = data.xpos[track_body]
                cam.lookat[2] = max(cam.lookat[2] - 0.3, 0.4)
            renderer.update_scene(data, camera=cam)
            frames.append(renderer.render().copy())
            if progress is not None:
                progress(i + 1, q.shape[0])
    return frames


def write_video(
    path: str | os.PathLike[str],
    model: mujoco.MjModel,
    t: Sequence[float] | NDArray[np.float64],
    qpos: NDArray[np.float64],
    *,
    fps: float = 30.0,
    progress: Progress | None = None,
    **render_kwargs: Any,
) -> Path:
    """Write an MP4 of the logged trajectory (times ``t`` [s], rows of ``qpos``) at ``fps`` frames/s.

    Frames are taken at the logged sample nearest to each video time, so playback is real time.
    """
    import imageio.v2 as imageio

    if not fps > 0:
        raise InvalidParameter("fps", fps, "> 0")
    ta = np.asarray(t, float)
    if ta.size < 2:
        raise InvalidParameter("trajectory length", ta.size, ">= 2 samples")
    times = np.arange(ta[0], ta[-1] + 1e-12, 1.0 / fps)
    idx = np.clip(np.searchsorted(ta, times), 0, ta.size - 1)
    frames = render_frames(model, np.asarray(qpos)[idx], progress=progress, **render_kwargs)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer: Any = imageio.get_writer(str(out), fps=fps, codec="libx264", quality=7, macro_block_size=8)
    with writer:
        for frame in frames:
            writer.append_data(frame)
    return out


def render_timelapse(
    model: mujoco.MjModel,
    t: Sequence[float] | NDArray[np.float64],
    qpos: NDArray[np.float64],
    times: Sequence[float],
    *,
    width: int = 320,
    height: int = 360,
    **render_kwargs: Any,
) -> NDArray[np.uint8]:
    """A horizontal strip of frames at the requested ``times`` [s] (seed Fig. 6(f) style)."""
    ta = np.asarray(t, float)
    idx = np.clip(np.searchsorted(ta, np.asarray(times, float)), 0, ta.size - 1)
    frames = render_frames(
        model,
        np.asarray(qpos)[idx],
        width=width,
        height=height,
        **render_kwargs,
    )
    return np.concatenate(frames, axis=1)
