"""The ``--video`` / ``--plot`` outputs of ``hlip cassie walk``, rendered from the run's log.

Imports are light (no matplotlib at parser-build time); the work is delegated to
:mod:`hlip.experiments.cassie_figures` (plots, videos).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hlip.sim.walk import WalkLog

__all__ = ["add_walk_output_arguments", "write_walk_outputs"]


def add_walk_output_arguments(parser: argparse.ArgumentParser) -> None:
    """``--video FILE.mp4`` and ``--plot FILE.png`` of ``hlip cassie walk``."""
    parser.add_argument(
        "--video",
        default=None,
        metavar="FILE.mp4",
        help="render an MP4 of the run after the simulation (from the logged qpos, 30 frames/s, "
        "camera following the pelvis; MUJOCO_GL=egl without a display)",
    )
    parser.add_argument(
        "--plot",
        default=None,
        metavar="FILE.png",
        help="plot the run as in seed Fig. 6 (a)-(e): phase plots with the H-LIP orbit, velocity, "
        "position, domain durations, step sizes",
    )


def write_walk_outputs(log: WalkLog, args: argparse.Namespace) -> list[Path]:
    """Write ``args.plot`` and ``args.video`` (when set) for a finished run; progress on stderr."""
    written: list[Path] = []
    plot = getattr(args, "plot", None)
    video = getattr(args, "video", None)
    if not plot and not video:
        return written
    from hlip.experiments.cassie_figures import plot_walk, video_walk

    if plot:
        written.append(plot_walk(log, plot))
        sys.stderr.write(f"hlip cassie walk: plot written to {written[-1]}\n")
    if video:
        state = {"next": 0.0}

        def progress(i: int, n: int) -> None:
            if i / n >= state["next"] or i == n:
                sys.stderr.write(f"hlip cassie walk: rendering frame {i}/{n}\n")
                sys.stderr.flush()
                state["next"] += 0.1

        written.append(video_walk(log, video, progress=progress))
        sys.stderr.write(f"hlip cassie walk: video written to {written[-1]}\n")
    return written
