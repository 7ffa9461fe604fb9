"""Command-line options shared by the ``hlip cassie`` commands, and how they set the config tree.

Every ``hlip cassie`` command builds one :class:`~hlip.sim.walk_config.WalkConfig` tree in this
order (later wins): the command's defaults, then ``--config FILE.toml|json``, then the shortcut flags
given on the command line (``--sagittal``, ``--coronal``, ``--velocity``, ``--duration``,
``--command-time``, ``--gait``, ``--gait-timing``, ``--aslip-leg``, ``--model``, ``--solver``,
``--model-error``, ``--qp``, ``--estimator``, ``--sensors``; each
sets one tree key, :data:`SHORTCUTS`), then each ``--set KEY=VALUE`` in order. A shortcut left out
leaves the key as the file (or the default) has it.
"""

from __future__ import annotations

import argparse

from hlip.apps.cli_common import finite_float
from hlip.cli_config import parse_assignment
from hlip.config import from_dict, load_file, set_dotted
from hlip.sim.walk_config import WalkConfig

__all__ = [
    "SHORTCUTS",
    "add_estimator_arguments",
    "add_model_argument",
    "add_orbit_arguments",
    "add_solver_argument",
    "resolve_walk_config",
]

# argparse destination -> dotted tree key
SHORTCUTS: dict[str, str] = {
    "sagittal": "sagittal",
    "coronal": "coronal",
    "velocity": "velocity",
    "duration": "duration",
    "command_time": "command_time",
    "gait": "planner.gait_source",
    "gait_timing": "planner.gait_timing",
    "aslip_leg": "planner.aslip_mapping.leg",
    "model": "robot.model",
    "solver": "wbc.solver.name",
    "model_error": "planner.gait.model_error",
    "qp": "wbc.weights.formulation",
    "estimator": "estimator.name",
    "sensors": "estimator.sensors.mode",
}


def add_orbit_arguments(parser: argparse.ArgumentParser, *, velocity_help: str) -> None:
    """``--sagittal``, ``--coronal`` and ``--velocity VX VY`` (shortcuts of the root keys)."""
    parser.add_argument("--sagittal", choices=("p1", "p2"), default=None, help="sagittal orbit (default p2)")
    parser.add_argument("--coronal", choices=("p1", "p2"), default=None, help="coronal orbit (default p2)")
    parser.add_argument(
        "--velocity",
        nargs=2,
        type=finite_float,
        default=None,
        metavar=("VX", "VY"),
        help=velocity_help,
    )


def add_model_argument(parser: argparse.ArgumentParser) -> None:
    """``--model PATH`` (``robot.model``)."""
    parser.add_argument(
        "--model", default=None, metavar="PATH", help="MJCF file instead of the Menagerie model (robot.model)"
    )


def add_solver_argument(parser: argparse.ArgumentParser) -> None:
    """``--solver active-set|proxqp|osqp|daqp`` (``wbc.solver.name``)."""
    parser.add_argument(
        "--solver",
        choices=("active-set", "proxqp", "osqp", "daqp"),
        default=None,
        help="QP solver (wbc.solver.name; default active-set)",
    )


def add_estimator_arguments(parser: argparse.ArgumentParser) -> None:
    """``--estimator truth|inekf`` (``estimator.name``) and ``--sensors ideal|noisy``
    (``estimator.sensors.mode``)."""
    parser.add_argument(
        "--estimator",
        choices=("truth", "inekf"),
        default=None,
        help="state estimator the controller reads (estimator.name): inekf (sensors -> closed chain -> "
        "contact -> InEKF, default; docs/estimation.md) or truth (the simulator's state, for comparison)",
    )
    parser.add_argument(
        "--sensors",
        choices=("ideal", "noisy"),
        default=None,
        help="sensor model of --estimator inekf (estimator.sensors.mode): noisy (declared noise, encoder "
        "quantisation, default; seed estimator.sensors.seed) or ideal (exact sensordata)",
    )


def resolve_walk_config(args: argparse.Namespace, default: WalkConfig | None = None) -> WalkConfig:
    """The tree of a command: ``default``, ``--config``, the shortcuts given, each ``--set``.

    Raises:
        ConfigError: a bad file, key or value (the CLI prints one line and exits 2).
    """
    cfg = default if default is not None else WalkConfig()
    path = getattr(args, "config", None)
    if path is not None:
        cfg = from_dict(WalkConfig, load_file(path), base=cfg)
    for dest, key in SHORTCUTS.items():
        value = getattr(args, dest, None)
        if value is not None:
            cfg = set_dotted(cfg, key, tuple(value) if isinstance(value, list) else value)
    for item in getattr(args, "config_set", None) or []:
        k, v = parse_assignment(item)
        cfg = set_dotted(cfg, k, v)
    return cfg
