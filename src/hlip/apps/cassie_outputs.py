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
    from hlip.sim.walk import WalkConfig, WalkLog

__all__ = [
    "add_walk_output_arguments",
    "check_walk_outputs",
    "save_log",
    "window_warnings",
    "write_walk_outputs",
]


def add_walk_output_arguments(parser: argparse.ArgumentParser) -> None:
    """``--video FILE.mp4`` and ``--plot FILE.png`` of ``hlip cassie walk``."""
    parser.add_argument(
        "--video",
        default=None,
        metavar="FILE.mp4",
        help="render an MP4 of the run after the simulation (from the logged qpos, 30 frames/s, "
        "camera following the pelvis; without a display EGL, else OSMesa, is chosen by itself)",
    )
    parser.add_argument(
        "--plot",
        default=None,
        metavar="FILE.png",
        help="plot the run as in seed Fig. 6 (a)-(e): phase plots with the H-LIP orbit, velocity, "
        "position, domain durations, step sizes",
    )


FINAL_WINDOW_S = 2.0  # [s] the window of WalkLog.final_velocity (its default; a test checks they agree)


def window_warnings(config: WalkConfig) -> tuple[str, ...]:
    """Why the run's final velocity will not be a converged one: its averaging window (the last
    :data:`FINAL_WINDOW_S`) begins before the velocity command has finished ramping
    (``command_time + command_ramp``). Empty for a zero command or a long enough run."""
    if not any(config.velocity):
        return ()
    ramp_end = config.command_time + config.command_ramp
    window_start = config.duration - FINAL_WINDOW_S
    if window_start >= ramp_end:
        return ()
    return (
        f"run too short for its averaging window: the final velocity averages the last "
        f"{FINAL_WINDOW_S:g} s (from t = {window_start:g} s), but the command ramps until "
        f"t = {ramp_end:g} s; use --duration >= {ramp_end + FINAL_WINDOW_S:g} s",
    )


def check_walk_outputs(args: argparse.Namespace) -> None:
    """Check ``--log`` (FILE.npz + FILE.json), ``--plot``, ``--video`` before the run (exit 2 on a
    path that cannot be written, see :mod:`hlip.cli_outputs`)."""
    from hlip.cli_outputs import check_output_file

    if getattr(args, "log", None):
        base = Path(args.log)
        base = base if base.suffix == ".npz" else base.with_suffix(".npz")
        check_output_file(base, "--log")
        check_output_file(base.with_suffix(".json"), "--log")
    for option in ("plot", "video"):
        if getattr(args, option, None):
            check_output_file(getattr(args, option), f"--{option}")
    if getattr(args, "video", None):
        from hlip.headless import check_offscreen_rendering

        check_offscreen_rendering()  # one line now, not a traceback after the run


def save_log(log: WalkLog, path: str) -> Path:
    """:meth:`WalkLog.save` to ``path`` (FILE.npz + FILE.json), both files renamed into place only
    once both are written."""
    from hlip.cli_outputs import atomic_outputs

    base = Path(path)
    base = base if base.suffix == ".npz" else base.with_suffix(".npz")
    with atomic_outputs([base, base.with_suffix(".json")]) as (tmp_npz, _tmp_json):
        log.save(tmp_npz)  # writes tmp_npz and tmp_npz.with_suffix(".json") == _tmp_json
    return base


def write_walk_outputs(log: WalkLog, args: argparse.Namespace) -> list[Path]:
    """Write ``args.plot`` and ``args.video`` (when set) for a finished run; progress on stderr."""
    written: list[Path] = []
    plot = getattr(args, "plot", None)
    video = getattr(args, "video", None)
    if not plot and not video:
        return written
    from hlip.cli_outputs import atomic_output
    from hlip.experiments.cassie_figures import plot_walk, video_walk

    if plot:
        with atomic_output(plot) as tmp:
            plot_walk(log, tmp)
        written.append(Path(plot))
        sys.stderr.write(f"hlip cassie walk: plot written to {written[-1]}\n")
    if video:
        state = {"next": 0.0}

        def progress(i: int, n: int) -> None:
            if i / n >= state["next"] or i == n:
                sys.stderr.write(f"hlip cassie walk: rendering frame {i}/{n}\n")
                sys.stderr.flush()
                state["next"] += 0.1

        with atomic_output(video) as tmp:
            video_walk(log, tmp, progress=progress)
        written.append(Path(video))
        sys.stderr.write(f"hlip cassie walk: video written to {written[-1]}\n")
    return written
