"""Sweep specs: a TOML file naming a base config, the axes to vary and what to keep.

A spec (every key optional but one of ``axes``/``cases``)::

    name = "envelope"          # a label for reports
    runner = "walk"            # the case runner (hlip.sweep.runner.RUNNERS)
    keep = ["final_velocity"]  # summary keys recorded per case (default: the runner's default_keep)
    timeout_s = 120            # per-case wall-time limit [s] (default 600)

    [base]                     # a partial config tree (hlip.config.from_dict on the runner's default)
    duration = 10.0

    [axes]                     # dotted key -> list of values: the full product
    sagittal = ["p1", "p2"]

    [[cases]]                  # listed cases: dotted key -> value, one table each
    velocity = [0.2, 0.0]

The cases are the listed ``cases`` (one empty case without them) times the product of the ``axes``;
a case's values override the axes' on the same key. A key written as a TOML dotted key
(``gait.t_ssp_s = [0.3, 0.4]``) or a quoted one (``"gait.t_ssp_s"``) is the same key.

:func:`parse_spec` resolves every case before anything runs: an unknown key, a bad value, an empty
axis, a combination rejected by the config's own validation, or two cases resolving to the same
config raise :class:`~hlip.errors.ConfigError` (one line naming the place, the value and what is valid).
A case's identity is :func:`hlip.config.config_hash` of its resolved config (what ``--resume`` skips).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hlip.config import config_hash, from_dict, load_toml, set_dotted, to_dict
from hlip.errors import ConfigError, InvalidParameter
from hlip.sweep.runner import CaseRunner, get_runner

__all__ = ["DEFAULT_TIMEOUT_S", "SPEC_KEYS", "Case", "SweepSpec", "load_spec", "parse_spec"]

SPEC_KEYS = ("name", "runner", "keep", "timeout_s", "base", "axes", "cases")
DEFAULT_TIMEOUT_S = 600.0


@dataclass(frozen=True)
class Case:
    """One resolved case: its place in the spec, the varied values (plain JSON), the config, its hash."""

    index: int
    axes: dict[str, Any]
    config: Any
    hash: str


@dataclass(frozen=True)
class SweepSpec:
    """A validated spec: every case resolved."""

    name: str
    runner_name: str
    runner: CaseRunner
    keep: tuple[str, ...]
    timeout_s: float
    base: Any
    cases: tuple[Case, ...]
    source: dict[str, Any]


def _fail(where: str, message: str) -> ConfigError:
    return ConfigError(where, None, "", message=f"{where}: {message}")


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested TOML tables as dotted keys (``{"gait": {"t": 1}}`` -> ``{"gait.t": 1}``)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.update(_flatten(value, dotted))
        else:
            out[dotted] = value
    return out


def _leaf(plain: Mapping[str, Any], key: str) -> Any:
    node: Any = plain
    for part in key.split("."):
        node = node[part]
    return node


def _apply(cfg: Any, assignments: Mapping[str, Any], where: str) -> Any:
    for key, value in assignments.items():
        try:
            cfg = set_dotted(cfg, key, value)
        except ConfigError as exc:
            raise _fail(where, str(exc)) from None
    return cfg


def parse_spec(data: Mapping[str, Any], *, where: str = "spec") -> SweepSpec:
    """Validate a spec (plain data, e.g. a parsed TOML file) and resolve all its cases."""
    for key in data:
        if key not in SPEC_KEYS:
            raise _fail(where, f"unknown key {key!r}: valid keys are {', '.join(SPEC_KEYS)}")
    runner_name = data.get("runner", "walk")
    try:
        runner = get_runner(runner_name)
    except InvalidParameter as exc:
        raise _fail(where, str(exc)) from None
    name = data.get("name", Path(where).stem)
    if not isinstance(name, str):
        raise _fail(where, f"invalid name = {name!r}: must be a string")
    keep = data.get("keep", list(runner.default_keep))
    if not isinstance(keep, list) or not keep:
        raise _fail(where, f"invalid keep = {keep!r}: must be a non-empty list of summary keys")
    for k in keep:
        if k not in runner.summary_keys:
            raise _fail(where, f"invalid keep entry {k!r}: must be one of {', '.join(runner.summary_keys)}")
    timeout = data.get("timeout_s", DEFAULT_TIMEOUT_S)
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not (0 < timeout < math.inf):
        raise _fail(where, f"invalid timeout_s = {timeout!r}: must be a finite number of seconds > 0")

    base_table = data.get("base", {})
    if not isinstance(base_table, Mapping):
        raise _fail(where, f"invalid base = {base_table!r}: must be a table (a partial config tree)")
    try:
        base = from_dict(runner.config_type, base_table, base=runner.default_config())
    except ConfigError as exc:
        raise _fail(f"{where} [base]", str(exc)) from None

    axes_table = data.get("axes", {})
    if not isinstance(axes_table, Mapping):
        raise _fail(where, f"invalid axes = {axes_table!r}: must be a table of dotted key = [values]")
    axes = _flatten(axes_table)
    for key, values in axes.items():
        if not isinstance(values, list):
            raise _fail(f"{where} [axes]", f"axis {key!r} = {values!r}: must be a list of values")
        if not values:
            raise _fail(f"{where} [axes]", f"axis {key!r} is empty: give at least one value")
    listed = data.get("cases", [{}])
    if not isinstance(listed, list) or not all(isinstance(c, Mapping) for c in listed):
        raise _fail(where, "invalid cases: must be an array of tables ([[cases]])")
    if not listed:
        raise _fail(where, "cases is empty: give at least one [[cases]] table or leave it out")
    if not axes and listed == [{}]:
        raise _fail(where, "nothing to sweep: give an [axes] table or [[cases]] tables")

    cases: list[Case] = []
    seen: dict[str, int] = {}
    keys = list(axes)
    for case_table in listed:
        case_values = _flatten(case_table)
        for combo in itertools.product(*(axes[k] for k in keys)):
            index = len(cases)
            assignments = {**dict(zip(keys, combo, strict=True)), **case_values}
            label = f"{where} case {index} ({', '.join(f'{k}={v!r}' for k, v in assignments.items())})"
            cfg = _apply(base, assignments, label)
            h = config_hash(cfg)
            if h in seen:
                raise _fail(label, f"resolves to the same config as case {seen[h]} (hash {h})")
            seen[h] = index
            plain = to_dict(cfg)
            cases.append(Case(index, {k: _leaf(plain, k) for k in assignments}, cfg, h))
    return SweepSpec(
        name=name,
        runner_name=runner_name,
        runner=runner,
        keep=tuple(keep),
        timeout_s=float(timeout),
        base=base,
        cases=tuple(cases),
        source=dict(data),
    )


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate the TOML spec at ``path`` (see :func:`parse_spec`)."""
    return parse_spec(load_toml(path), where=str(path))
