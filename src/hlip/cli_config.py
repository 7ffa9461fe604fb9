"""Command-line glue of the config tree (:mod:`hlip.config`): ``--config``, ``--set``, ``--print-config``.

A command adds the options with :func:`add_config_arguments` and builds its settings with
:func:`resolve_config`: the default tree, then the file of ``--config FILE.toml|json`` (its keys
replace the defaults; the others stay), then each ``--set KEY=VALUE`` in the order given. A bad file,
key or value raises :class:`~hlip.errors.ConfigError`, which :func:`hlip.cli.main` prints as one line
``hlip: error: ...`` with exit code 2. ``--print-config`` is answered by :func:`print_config_if_asked`.
"""

from __future__ import annotations

import argparse
import sys
from typing import TypeVar

from hlip.config import dumps, from_dict, load_file, set_dotted
from hlip.errors import ConfigError

__all__ = ["add_config_arguments", "parse_assignment", "print_config_if_asked", "resolve_config"]

T = TypeVar("T")


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--config FILE``, repeatable ``--set KEY=VALUE`` and ``--print-config`` to ``parser``."""
    group = parser.add_argument_group("configuration")
    group.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="settings file (.toml or .json, a partial config tree); applied before --set",
    )
    group.add_argument(
        "--set",
        dest="config_set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="set one dotted config key, e.g. --set planner.gait.t_ssp_s=0.4 (repeatable, applied in order)",
    )
    group.add_argument(
        "--print-config",
        action="store_true",
        help="print the resolved config tree as JSON and exit",
    )


def parse_assignment(text: str) -> tuple[str, str]:
    """``"KEY=VALUE"`` as ``(KEY, VALUE)`` (split at the first ``=``; spaces around KEY dropped)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError("--set", text, "KEY=VALUE with a dotted config key, e.g. planner.gait.t_ssp_s=0.4")
    return key.strip(), value


def resolve_config(default_cfg: T, args: argparse.Namespace) -> T:
    """``default_cfg`` updated by ``args.config`` (a file) and then each ``args.config_set``."""
    cfg = default_cfg
    path = getattr(args, "config", None)
    if path is not None:
        cfg = from_dict(type(default_cfg), load_file(path), base=default_cfg)
    for item in getattr(args, "config_set", None) or []:
        key, value = parse_assignment(item)
        cfg = set_dotted(cfg, key, value)
    return cfg


def print_config_if_asked(cfg: object, args: argparse.Namespace) -> bool:
    """Print ``cfg`` as indented canonical JSON on stdout when ``--print-config`` was given; returns
    whether it printed (the command then exits 0 without running)."""
    if not getattr(args, "print_config", False):
        return False
    sys.stdout.write(dumps(cfg, indent=2) + "\n")
    return True
