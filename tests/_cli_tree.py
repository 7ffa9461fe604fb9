"""The ``hlip`` parser tree as data, for the tests that keep docs/cli.md and the JSON schemas in step
with the commands (shared by test_cli_docs.py and test_cli_schemas.py)."""

from __future__ import annotations

import argparse
from collections.abc import Iterator

from hlip.cli import build_parser


def leaf_commands(
    parser: argparse.ArgumentParser | None = None, path: tuple[str, ...] = ()
) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """Every runnable command as (path, parser), e.g. (("orbit", "p1"), <parser>)."""
    p = build_parser() if parser is None else parser
    subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, p
        return
    for action in subs:
        for name, child in action.choices.items():
            yield from leaf_commands(child, (*path, name))


def long_options(parser: argparse.ArgumentParser) -> list[str]:
    """The long option strings of ``parser`` (``--help`` excluded), and its positionals' metavars."""
    out: list[str] = []
    for a in parser._actions:
        if isinstance(a, argparse._HelpAction | argparse._SubParsersAction):
            continue
        longs = [s for s in a.option_strings if s.startswith("--")]
        if longs:
            out.append(longs[0])
        elif not a.option_strings:
            out.append(str(a.metavar or a.dest))
    return out


def has_json(parser: argparse.ArgumentParser) -> bool:
    return "--json" in long_options(parser)
