"""hlip.config (config trees) and hlip.cli_config: round trips, dotted keys, every error, the hash."""

from __future__ import annotations

import argparse
import enum
import hashlib
import json
import sys
import types
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pytest

from hlip import cli, config
from hlip.cli_config import add_config_arguments, parse_assignment, print_config_if_asked, resolve_config
from hlip.errors import ConfigError, InvalidParameter


class Mode(enum.Enum):
    FAST = "fast"
    SAFE = "safe"


@dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    window: int = 3

    def __post_init__(self) -> None:
        if not self.gain > 0:
            raise InvalidParameter("gain", self.gain, "a number > 0")


@dataclass(frozen=True)
class Kick:
    t_s: float
    force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Tree:
    rate: float = 0.5
    count: int = 2
    flag: bool = False
    name: str = "walk"
    kind: Literal["p1", "p2"] = "p2"
    mode: Mode = Mode.SAFE
    gains: tuple[float, ...] = (1.0, 2.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    limit: float | None = None
    inner: Inner = field(default_factory=Inner)
    extra: Inner | None = None
    kicks: tuple[Kick, ...] = ()

    def __post_init__(self) -> None:
        if self.count < 0:
            raise InvalidParameter("count", self.count, "an integer >= 0")


FULL = Tree(
    rate=1e-3,
    count=7,
    flag=True,
    name="a b",
    kind="p1",
    mode=Mode.FAST,
    gains=(0.5, -1.5, 3.0),
    velocity=(0.2, -0.1),
    limit=2.5,
    inner=Inner(gain=2.0, window=5),
    extra=Inner(gain=0.5, window=1),
    kicks=(Kick(1.0, (10.0, 0.0, 0.0)), Kick(2.5, (0.0, -20.0, 0.0))),
)

FULL_TOML = """
rate = 1e-3
count = 7
flag = true
name = "a b"
kind = "p1"
mode = "fast"
gains = [0.5, -1.5, 3]
velocity = [0.2, -0.1]
limit = 2.5

[inner]
gain = 2
window = 5

[extra]
gain = 0.5
window = 1

[[kicks]]
t_s = 1
force_n = [10, 0, 0]

[[kicks]]
t_s = 2.5
force_n = [0, -20, 0]
"""


def _error(fn: Any, *args: Any, **kwargs: Any) -> str:
    with pytest.raises(ConfigError) as info:
        fn(*args, **kwargs)
    text = str(info.value)
    assert "\n" not in text
    return text


# --- round trips ---------------------------------------------------------------------------------


def test_to_dict_is_plain_json() -> None:
    d = config.to_dict(FULL)
    assert d["mode"] == "fast"
    assert d["gains"] == [0.5, -1.5, 3.0]
    assert d["inner"] == {"gain": 2.0, "window": 5}
    assert d["kicks"][1] == {"t_s": 2.5, "force_n": [0.0, -20.0, 0.0]}
    assert d["limit"] == 2.5 and config.to_dict(Tree())["extra"] is None
    assert json.loads(json.dumps(d)) == d


def test_dict_round_trip_every_field_type() -> None:
    assert config.from_dict(Tree, config.to_dict(FULL)) == FULL
    assert config.from_dict(Tree, config.to_dict(Tree())) == Tree()


def test_toml_and_json_round_trip(tmp_path: Path) -> None:
    toml = tmp_path / "tree.toml"
    toml.write_text(FULL_TOML)
    from_toml = config.from_dict(Tree, config.load_file(toml))
    assert from_toml == FULL
    assert config.load_toml(toml) == config.load_file(toml)
    js = tmp_path / "tree.json"
    js.write_text(config.dumps(FULL))
    assert config.from_dict(Tree, config.load_file(js)) == FULL
    assert config.dumps(from_toml) == config.dumps(FULL)  # ints in the TOML became floats


def test_missing_keys_take_defaults_or_base() -> None:
    assert config.from_dict(Tree, {"count": 4}) == Tree(count=4)
    got = config.from_dict(Tree, {"inner": {"window": 9}, "rate": 2}, base=FULL)
    assert got == replace(FULL, rate=2.0, inner=Inner(gain=2.0, window=9))
    assert config.from_dict(Tree, {"extra": {"window": 4}}) == Tree(extra=Inner(window=4))
    assert config.from_dict(Tree, {"extra": None}, base=FULL).extra is None


def test_numpy_values_are_accepted_and_normalised() -> None:
    got = config.from_dict(Tree, {"rate": np.float32(0.25), "count": np.int64(3), "gains": np.array([1, 2])})
    assert got == Tree(rate=0.25, count=3, gains=(1.0, 2.0))
    assert type(got.rate) is float and type(got.count) is int and type(got.gains[0]) is float


# --- dotted keys ---------------------------------------------------------------------------------


def test_keys_lists_every_leaf() -> None:
    assert config.keys(Tree) == [
        "rate", "count", "flag", "name", "kind", "mode", "gains", "velocity", "limit",
        "inner.gain", "inner.window", "extra.gain", "extra.window", "kicks",
    ]  # fmt: skip
    assert config.keys(FULL) == config.keys(Tree)


def test_get_dotted() -> None:
    assert config.get_dotted(FULL, "inner.window") == 5
    assert config.get_dotted(FULL, "inner") == Inner(2.0, 5)
    assert config.get_dotted(FULL, "mode") is Mode.FAST
    assert "'inner.nope'" in _error(config.get_dotted, FULL, "inner.nope")
    assert "null" in _error(config.get_dotted, Tree(), "extra.gain")


@pytest.mark.parametrize(
    ("key", "text", "expected"),
    [
        ("rate", "1e-3", 1e-3),
        ("rate", "-2", -2.0),
        ("count", "12", 12),
        ("flag", "true", True),
        ("flag", "FALSE", False),
        ("flag", "yes", True),
        ("name", "1e-3", "1e-3"),
        ("kind", "p1", "p1"),
        ("mode", "fast", Mode.FAST),
        ("mode", "FAST", Mode.FAST),
        ("gains", "0.2,0", (0.2, 0.0)),
        ("gains", "[0.2, 0, -1e-1]", (0.2, 0.0, -0.1)),
        ("gains", "[]", ()),
        ("velocity", "0.3, -0.2", (0.3, -0.2)),
        ("limit", "none", None),
        ("limit", "4", 4.0),
        ("inner.gain", "3.5", 3.5),
        ("inner", '{"window": 8}', Inner(gain=2.0, window=8)),
        ("kicks", '[{"t_s": 4, "force_n": [1, 2, 3]}]', (Kick(4.0, (1.0, 2.0, 3.0)),)),
    ],
)
def test_set_dotted_parses_text_by_field_type(key: str, text: str, expected: Any) -> None:
    got = config.set_dotted(FULL, key, text)
    assert config.get_dotted(got, key) == expected
    assert type(config.get_dotted(got, key)) is type(expected)
    others = [k for k in config.keys(Tree) if k != key and not k.startswith(key + ".")]
    assert all(config.get_dotted(got, k) == config.get_dotted(FULL, k) for k in others)


def test_set_dotted_python_values_and_immutability() -> None:
    got = config.set_dotted(FULL, "velocity", [0.1, 0])
    assert got.velocity == (0.1, 0.0) and FULL.velocity == (0.2, -0.1)
    assert config.set_dotted(FULL, "mode", Mode.SAFE).mode is Mode.SAFE
    assert config.set_dotted(FULL, "count", 9).count == 9


def test_set_below_a_null_node_fills_defaults() -> None:
    assert config.set_dotted(Tree(), "extra.window", "6").extra == Inner(gain=1.0, window=6)


# --- every error path ------------------------------------------------------------------------------


def test_unknown_key_names_it_and_the_valid_keys() -> None:
    msg = _error(config.from_dict, Tree, {"rat": 1.0})
    assert "'rat'" in msg and "rate, count, flag" in msg and "kicks" in msg
    msg = _error(config.from_dict, Tree, {"inner": {"gian": 1.0}})
    assert "'inner.gian'" in msg and "valid keys of 'inner' are gain, window" in msg
    msg = _error(config.set_dotted, FULL, "inner.gian", "1")
    assert "'inner.gian'" in msg and "gain, window" in msg
    assert "'rate' is a leaf" in _error(config.set_dotted, FULL, "rate.x", "1")
    assert "dotted config key" in _error(config.set_dotted, FULL, "inner.", "1")


@pytest.mark.parametrize(
    ("data", "fragments"),
    [
        ({"rate": "fast"}, ["rate", "'fast'", "a number"]),
        ({"rate": True}, ["rate", "True", "a number"]),
        ({"count": 2.5}, ["count", "2.5", "an integer"]),
        ({"flag": 1}, ["flag", "1", "true or false"]),
        ({"name": 3}, ["name", "3", "a string"]),
        ({"kind": "p3"}, ["kind", "'p3'", "one of 'p1', 'p2'"]),
        ({"mode": "slow"}, ["mode", "'slow'", "one of 'fast', 'safe'"]),
        ({"gains": 1.0}, ["gains", "1.0", "a list of (a number)"]),
        ({"gains": [1, "x"]}, ["gains", "'x'", "a list of (a number)"]),
        ({"velocity": [1, 2, 3]}, ["velocity", "[1, 2, 3]", "a list of 2 items"]),
        ({"limit": "big"}, ["limit", "'big'", "a number or null"]),
        ({"inner": 3}, ["inner", "3", "a table with keys gain, window"]),
        ({"inner": {"window": "3"}}, ["inner.window", "'3'", "an integer"]),
        ({"kicks": [{"t_s": "now"}]}, ["kicks[0].t_s", "'now'", "a number"]),
        ({"kicks": [{"force_n": [0, 0, 0]}]}, ["kicks[0]", "t_s"]),
    ],
)
def test_wrong_types_and_choices(data: dict[str, Any], fragments: list[str]) -> None:
    msg = _error(config.from_dict, Tree, data)
    for fragment in fragments:
        assert fragment in msg, (fragment, msg)


def test_post_init_errors_carry_the_dotted_key() -> None:
    msg = _error(config.from_dict, Tree, {"inner": {"gain": -1}})
    assert msg == "invalid inner.gain = -1.0: must be a number > 0"
    assert _error(config.set_dotted, FULL, "count", "-3") == "invalid count = -3: must be an integer >= 0"
    with pytest.raises(ConfigError) as info:
        config.set_dotted(FULL, "extra.gain", "0")
    assert isinstance(info.value, InvalidParameter) and info.value.name == "extra.gain"


@pytest.mark.parametrize(
    ("key", "text", "fragment"),
    [
        ("rate", "1e-3x", "a number"),
        ("count", "1.5", "an integer"),
        ("flag", "maybe", "true or false"),
        ("kind", "P3", "one of 'p1', 'p2'"),
        ("mode", "slow", "one of 'fast', 'safe'"),
        ("gains", "0.2,a", "a list of (a number)"),
        ("velocity", "0.2", "a list of 2 items"),
        ("inner", "{window: 8", "JSON text of a table"),
    ],
)
def test_set_dotted_bad_text(key: str, text: str, fragment: str) -> None:
    msg = _error(config.set_dotted, FULL, key, text)
    assert msg.startswith(f"invalid {key} = {text!r}: must be") and fragment in msg


def test_file_errors(tmp_path: Path) -> None:
    assert "a readable file" in _error(config.load_file, tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("rate = = 1\n")
    assert "valid TOML" in _error(config.load_file, bad)
    assert "a .toml or .json file" in _error(config.load_file, tmp_path / "x.yaml")
    arr = tmp_path / "arr.json"
    arr.write_text("[1, 2]")
    assert "a JSON object" in _error(config.load_file, arr)
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    assert "valid JSON" in _error(config.load_file, broken)


# --- canonical text and hash -----------------------------------------------------------------------


def test_dumps_is_canonical_and_hash_is_its_sha256() -> None:
    text = config.dumps(FULL)
    assert json.loads(text) == config.to_dict(FULL)
    assert list(json.loads(text)) == sorted(config.to_dict(FULL))
    assert config.config_hash(FULL) == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert len(config.config_hash(FULL)) == 16 and int(config.config_hash(FULL), 16) >= 0
    reordered = dict(reversed(list(config.to_dict(FULL).items())))
    assert config.config_hash(config.from_dict(Tree, reordered)) == config.config_hash(FULL)
    # The hash of a fixed tree is pinned: it must not change between processes or releases.
    assert config.config_hash(Inner()) == hashlib.sha256(b'{"gain":1.0,"window":3}').hexdigest()[:16]


@pytest.mark.parametrize("key", config.keys(Tree))
def test_hash_changes_with_every_leaf(key: str) -> None:
    other = {
        "rate": "0.75",
        "count": "3",
        "flag": "false",
        "name": "b",
        "kind": "p2",
        "mode": "safe",
        "gains": "0.5,-1.5",
        "velocity": "0.2,0.1",
        "limit": "none",
        "inner.gain": "2.5",
        "inner.window": "6",
        "extra.gain": "0.25",
        "extra.window": "2",
        "kicks": "[]",
    }[key]
    changed = config.set_dotted(FULL, key, other)
    assert changed != FULL
    assert config.config_hash(changed) != config.config_hash(FULL)


# --- CLI glue ------------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    parser = cli.ArgumentParser(prog="t")
    add_config_arguments(parser)
    return parser


def test_resolve_config_applies_file_then_sets_in_order(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('rate = 0.1\nname = "file"\n[inner]\nwindow = 4\n')
    args = _parser().parse_args(
        ["--config", str(path), "--set", "rate=0.2", "--set", "inner.gain=3", "--set", "rate=0.3"]
    )
    got = resolve_config(Tree(count=5), args)
    assert got == Tree(rate=0.3, count=5, name="file", inner=Inner(gain=3.0, window=4))
    assert resolve_config(FULL, _parser().parse_args([])) == FULL
    assert parse_assignment("velocity = 0.2,0=x") == ("velocity", " 0.2,0=x")
    assert "KEY=VALUE" in _error(parse_assignment, "rate")


def test_print_config(capsys: pytest.CaptureFixture[str]) -> None:
    assert not print_config_if_asked(FULL, _parser().parse_args([]))
    assert print_config_if_asked(FULL, _parser().parse_args(["--print-config"]))
    assert json.loads(capsys.readouterr().out) == config.to_dict(FULL)


def _fake_command_module() -> types.ModuleType:
    module = types.ModuleType("fake_config_command")

    def run(args: argparse.Namespace) -> int:
        cfg = resolve_config(Tree(), args)
        if print_config_if_asked(cfg, args):
            return 0
        sys.stdout.write(f"rate={cfg.rate}\n")
        return 0

    def register(sub: Any) -> None:
        p = sub.add_parser("fake")
        add_config_arguments(p)
        p.set_defaults(func=run)

    module.register = register  # type: ignore[attr-defined]
    return module


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (
            ["--set", "inner.gian=1"],
            "unknown config key 'inner.gian': valid keys of 'inner' are gain, window",
        ),
        (["--set", "kind=p3"], "invalid kind = 'p3': must be one of 'p1', 'p2'"),
        (["--set", "rate"], "invalid --set = 'rate': must be KEY=VALUE"),
        (["--config", "nope.toml"], "invalid config file = 'nope.toml'"),
    ],
)
def test_cli_bad_config_exits_2_with_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str
) -> None:
    monkeypatch.setitem(sys.modules, "fake_config_command", _fake_command_module())
    monkeypatch.setattr(cli, "_COMMAND_MODULES", ("fake_config_command",))
    assert cli.main(["fake", "--set", "rate=0.125"]) == 0
    assert capsys.readouterr().out == "rate=0.125\n"
    assert cli.main(["fake", *argv]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("hlip: error: ") and err.count("\n") == 1 and fragment in err, err


def test_walk_config_is_a_config_tree() -> None:
    """The existing Cassie WalkConfig (nested GaitParams, a tuple of Push) goes through the tree API."""
    from hlip.sim.walk import Push, WalkConfig

    cfg = WalkConfig(velocity=(0.2, 0.0), pushes=(Push(4.0, 0.1, (50.0, 0.0, 0.0)),))
    assert config.from_dict(WalkConfig, json.loads(config.dumps(cfg))) == cfg
    moved = config.set_dotted(cfg, "planner.gait.t_ssp_s", "0.4")
    assert moved.planner.gait.t_ssp_s == 0.4 and config.config_hash(moved) != config.config_hash(cfg)
    assert _error(config.set_dotted, cfg, "velocity", "2,0").startswith("invalid velocity = (2.0, 0.0)")
