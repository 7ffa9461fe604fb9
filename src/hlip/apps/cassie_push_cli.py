"""``hlip cassie push``: the largest pelvis push one composition survives while walking.

The study itself is :mod:`hlip.experiments.cassie_push`; this module is its command line. The walks
take the config tree's settings (``--config``, the shortcuts ``--solver``, ``--estimator``,
``--sensors``, then ``--set``, in that order as for ``hlip cassie walk``), with the composition,
command and duration of the push settings; ``--print-config`` prints that tree.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, replace
from typing import Any

from hlip.apps.cassie_args import add_estimator_arguments, add_solver_argument, resolve_walk_config
from hlip.apps.cli_common import MAX_SIM_TIME_S, bounded_float, emit, finite_float, positive_float
from hlip.cli_config import add_config_arguments, print_config_if_asked
from hlip.errors import InvalidParameter
from hlip.experiments.cassie_push import (
    DIRECTIONS,
    MAX_PULSE_S,
    PushSettings,
    max_survivable_push,
    push_base_config,
    result_json,
)

__all__ = ["add_push_arguments", "cli_push", "register_push"]


def _stderr(msg: str) -> None:
    sys.stderr.write(f"cassie push: {msg}\n")
    sys.stderr.flush()


def register_push(csub: Any) -> None:
    """Add ``hlip cassie push`` to the ``cassie`` subparsers."""
    push = csub.add_parser(
        "push",
        help="largest 0.1 s pelvis push a composition survives while walking",
        description="Walk, apply one force pulse to the pelvis (external, MuJoCo xfrc_applied) at "
        "--push-time, and search the largest magnitude (multiples of --step up to --max) after which "
        "the robot stays up for --observe seconds.",
    )
    add_push_arguments(push)
    add_config_arguments(push)
    add_solver_argument(push)
    add_estimator_arguments(push)
    push.set_defaults(func=cli_push)


def add_push_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``hlip cassie push``."""
    seconds = bounded_float(0.0, MAX_SIM_TIME_S, "s", open_lo=True)
    d = PushSettings()
    parser.add_argument("--sagittal", choices=("p1", "p2"), default="p1", help="sagittal orbit (default p1)")
    parser.add_argument("--coronal", choices=("p1", "p2"), default="p2", help="coronal orbit (default p2)")
    parser.add_argument(
        "--direction",
        choices=tuple(DIRECTIONS),
        default="lateral",
        help="push direction (default lateral = +y)",
    )
    parser.add_argument(
        "--velocity",
        nargs=2,
        type=finite_float,
        default=d.velocity,
        metavar=("VX", "VY"),
        help=f"commanded walking velocity [m/s] (default {d.velocity[0]:g} {d.velocity[1]:g})",
    )
    parser.add_argument(
        "--command-time",
        type=seconds,
        default=d.command_time_s,
        help=f"command start [s] ({d.command_time_s:g})",
    )
    parser.add_argument(
        "--push-time", type=seconds, default=d.push_time_s, help=f"pulse start [s] ({d.push_time_s:g})"
    )
    parser.add_argument(
        "--pulse",
        type=bounded_float(0.0, MAX_PULSE_S, "s", open_lo=True),
        default=d.pulse_s,
        help=f"pulse duration [s], at most {MAX_PULSE_S:g} ({d.pulse_s:g})",
    )
    parser.add_argument(
        "--observe",
        type=seconds,
        default=d.observe_s,
        help=f"time to stay up after the pulse [s] ({d.observe_s:g})",
    )
    parser.add_argument(
        "--step", type=positive_float, default=d.step_n, help=f"ladder step [N] ({d.step_n:g})"
    )
    parser.add_argument(
        "--max", type=positive_float, default=d.max_n, help=f"largest magnitude tried [N] ({d.max_n:g})"
    )
    parser.add_argument(
        "--strategy", choices=("bisection", "ladder"), default=d.strategy, help=f"search ({d.strategy})"
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON on stdout")


def cli_push(args: argparse.Namespace) -> int:
    """Handler of ``hlip cassie push``: the largest surviving pulse for one composition/direction."""
    vx, vy = args.velocity
    settings = PushSettings(
        velocity=(float(vx), float(vy)),
        command_time_s=args.command_time,
        push_time_s=args.push_time,
        pulse_s=args.pulse,
        observe_s=args.observe,
        step_n=args.step,
        max_n=args.max,
        strategy=args.strategy,
    )
    if settings.duration_s > MAX_SIM_TIME_S:
        raise InvalidParameter(
            "--push-time + --pulse + --observe", round(settings.duration_s, 6), f"<= {MAX_SIM_TIME_S:g} s"
        )
    base = push_base_config(args.sagittal, args.coronal, settings)  # validates the velocity
    # file, shortcuts (the push's own composition and command, --solver, --estimator, --sensors), --set
    tree = resolve_walk_config(args, replace(base, velocity=settings.velocity))
    if print_config_if_asked(push_base_config(args.sagittal, args.coronal, settings, tree), args):
        return 0
    result = max_survivable_push(
        base.sagittal, base.coronal, args.direction, settings, progress=_stderr, tree=tree
    )
    payload = {**result_json(result), "settings": {**asdict(settings), "duration_s": settings.duration_s}}

    def text() -> str:
        bound = ">= " if result.censored else ""
        lines = [
            f"{result.composition} {result.direction}: largest surviving {settings.pulse_s:g} s push "
            f"{bound}{result.max_survived_n:g} N ({bound}{result.max_survived_n * settings.pulse_s:g} N s)"
        ]
        lines += [
            f"  {t.magnitude_n:6g} N: " + ("survived" if t.survived else f"fell at t = {t.end_time_s:.2f} s")
            for t in result.trials
        ]
        return "\n".join(lines)

    emit(payload, args.json, text)
    return 0
