"""Simulation utilities shared by the robot layers (video rendering)."""

from hlip.sim.video import render_frames, render_timelapse, write_video

__all__ = ["render_frames", "render_timelapse", "write_video"]
