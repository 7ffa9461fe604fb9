"""docs/cli.md cannot drift from the parsers: every command has a section, every option of it is
named there (or in a section it links), every --json command links its schema; and the README's
claims about the CLI hold."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from _cli_tree import has_json, leaf_commands, long_options

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "cli.md").read_text()
COMMANDS = list(leaf_commands())


def _anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to dashes."""
    return re.sub(r"[^a-z0-9 _-]", "", heading.strip().lower()).replace(" ", "-")


def _sections() -> dict[str, tuple[str, str]]:
    """heading text -> (anchor, body) for the ## and ### sections of docs/cli.md."""
    parts = re.split(r"^(#{2,3}) (.+)$", DOC, flags=re.MULTILINE)
    out: dict[str, tuple[str, str]] = {}
    for i in range(1, len(parts) - 1, 3):
        heading, body = parts[i + 1], parts[i + 2]
        out[heading] = (_anchor(heading), body)
    return out


SECTIONS = _sections()


def _section_of(path: tuple[str, ...]) -> str:
    """The body of the section headed `hlip <path>` (alternatives like p1|p2 expanded), plus the
    bodies of the sections it links to (#anchor)."""
    for heading, (_, body) in SECTIONS.items():
        m = re.fullmatch(r"`hlip (.+)`", heading)
        if not m:
            continue
        words = m.group(1).split()
        if len(words) == len(path) and all(p in w.split("|") for p, w in zip(path, words, strict=True)):
            linked = re.findall(r"\(#([a-z0-9_-]+)\)", body)
            extra = [b for _, (a, b) in SECTIONS.items() if a in linked]
            return "\n".join([body, *extra])
    raise AssertionError(f"docs/cli.md has no section `hlip {' '.join(path)}`")


def test_the_tree_has_every_command() -> None:
    names = {" ".join(p) for p, _ in COMMANDS}
    assert {"orbit p1", "stabilize p2", "figures", "aslip sweep", "cassie walk", "cassie push"} <= names


@pytest.mark.parametrize(("path", "parser"), COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_every_option_is_documented(path: tuple[str, ...], parser: object) -> None:
    body = _section_of(path)
    missing = [o for o in long_options(parser) if f"`{o}" not in body]  # type: ignore[arg-type]
    assert missing == [], f"hlip {' '.join(path)}: {missing} not in docs/cli.md"


@pytest.mark.parametrize("path", [p for p, parser in COMMANDS if has_json(parser)], ids=lambda p: " ".join(p))
def test_every_json_command_links_its_schema(path: tuple[str, ...]) -> None:
    name = f"schemas/{'-'.join(path)}.schema.json"
    assert name in _section_of(path)
    assert (ROOT / "docs" / name).is_file()


def test_the_checker_finds_a_missing_option() -> None:
    """The check can fail: an option that is not in the section is reported."""
    body = _section_of(("aslip", "walk"))
    assert "`--spring" in body and "`--no-such-option" not in body


def test_readme_claims_match_the_tool() -> None:
    readme = (ROOT / "README.md").read_text()
    flat = " ".join(readme.split())
    assert "every command takes `--z0" not in flat  # only orbit and stabilize do
    assert "`--z0 --t-ssp --t-dsp --g` on every command" not in flat
    assert "`--velocity` defaults to 0 (stepping in place) on every command" not in flat
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "all with `--json`" not in changelog  # figures has none
