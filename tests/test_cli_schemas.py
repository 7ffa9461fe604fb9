"""One JSON vocabulary, documented as a JSON Schema per command (docs/schemas/): every command with
``--json`` has a schema, every number in a schema names its unit, and each command's real output
validates against its schema (no key undocumented: ``additionalProperties`` is false)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from _cli_tree import has_json, leaf_commands
from hlip.cli import main

SCHEMAS = Path(__file__).resolve().parents[1] / "docs" / "schemas"
JSON_COMMANDS = [path for path, parser in leaf_commands() if has_json(parser)]

# One short, representative invocation per --json command (a new command must add one here).
EXAMPLES: dict[tuple[str, ...], list[str]] = {
    ("orbit", "p1"): ["--velocity", "0.5"],
    ("orbit", "p2"): ["--velocity", "0.3", "--x-minus", "0.05"],
    ("stabilize", "p1"): ["--velocity", "0.3", "--x0", "0.1", "--v0", "0.2", "--steps", "4"],
    ("stabilize", "p2"): ["--velocity", "0.3", "--x0", "0.0", "--v0", "0.1", "--steps", "4"],
    ("aslip", "optimize"): ["--out", "{tmp}/gait.json"],
    ("aslip", "walk"): ["--velocity", "0.3", "--orbit", "p2", "--duration", "4"],
    ("aslip", "sweep"): ["--velocities", "0.2,0.4"],
    ("cassie", "walk"): ["--velocity", "0.2", "0", "--duration", "1.5"],
    ("sweep",): [
        str(Path(__file__).parent / "data" / "sweep_tiny.toml"),
        "--out",
        "{tmp}/sweep",
        "--jobs",
        "1",
    ],
    ("cassie", "push"): [
        "--command-time",
        "0.5",
        "--push-time",
        "1",
        "--observe",
        "0.3",
        "--step",
        "100",
        "--max",
        "100",
    ],
}
FAST = {("orbit", "p1"), ("orbit", "p2"), ("stabilize", "p1"), ("stabilize", "p2")}


def _schema(path: tuple[str, ...]) -> dict[str, Any]:
    return json.loads((SCHEMAS / f"{'-'.join(path)}.schema.json").read_text())


def _numbers_without_unit(node: Any, where: str = "") -> list[str]:
    bad: list[str] = []
    if isinstance(node, dict):
        types = node.get("type")
        types = types if isinstance(types, list) else [types]
        if ("number" in types or "integer" in types) and "unit" not in node:
            bad.append(where or "/")
        for k, v in node.items():
            bad += _numbers_without_unit(v, f"{where}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            bad += _numbers_without_unit(v, f"{where}/{i}")
    return bad


def test_every_json_command_has_a_schema_and_an_example() -> None:
    assert len(JSON_COMMANDS) >= 9
    files = {p.name for p in SCHEMAS.glob("*.schema.json")}
    expected = {f"{'-'.join(path)}.schema.json" for path in JSON_COMMANDS}
    assert expected == files, expected ^ files
    assert set(EXAMPLES) == set(JSON_COMMANDS)


@pytest.mark.parametrize("path", JSON_COMMANDS, ids="-".join)
def test_schema_is_valid_and_every_number_has_a_unit(path: tuple[str, ...]) -> None:
    schema = _schema(path)
    jsonschema.Draft202012Validator.check_schema(schema)
    assert _numbers_without_unit(schema) == []
    assert schema["additionalProperties"] is False


def _run_and_validate(path: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = [*path, *(a.replace("{tmp}", str(tmp_path)) for a in EXAMPLES[path]), "--json"]
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    jsonschema.validate(json.loads(out), _schema(path), cls=jsonschema.Draft202012Validator)


@pytest.mark.parametrize("path", sorted(p for p in JSON_COMMANDS if p in FAST), ids="-".join)
def test_fast_command_output_matches_its_schema(
    path: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _run_and_validate(path, tmp_path, capsys)


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(p for p in JSON_COMMANDS if p not in FAST), ids="-".join)
def test_simulating_command_output_matches_its_schema(
    path: tuple[str, ...], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _run_and_validate(path, tmp_path, capsys)


def test_schema_rejects_an_undocumented_key(capsys: pytest.CaptureFixture[str]) -> None:
    """The check can fail: an extra key, or the old upper-case enum, is an error."""
    schema = _schema(("orbit", "p1"))
    assert main(["orbit", "p1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, schema)
    for bad in ({**doc, "extra": 1.0}, {**doc, "orbit": "P1"}, {**doc, "velocity": "0.5"}):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)
