"""Config trees: nested frozen dataclasses to and from plain dicts, TOML/JSON files and dotted keys.

A *config tree* is a frozen dataclass whose fields are typed with ``float``, ``int``, ``bool``,
``str``, ``Literal[...]``, an :class:`~enum.Enum` (stored by value), ``tuple[X, ...]`` or a fixed
``tuple[X, Y]``, ``X | None`` and nested dataclasses (also inside tuples). This module is the bottom
layer every settings tree uses (stdlib + numpy only; of hlip it imports only :mod:`hlip.errors`):

- :func:`to_dict` / :func:`from_dict`: JSON-able plain dicts, strict on the way in (an unknown key,
  a wrong type or a value outside a ``Literal`` raises :class:`~hlip.errors.ConfigError` naming the
  dotted key, the bad value and the valid choices; ``__post_init__`` validation errors are re-raised
  with the dotted key). Missing keys keep the defaults, or the values of ``base``.
- :func:`set_dotted` / :func:`get_dotted` / :func:`keys`: one leaf by its dotted key
  (``"planner.gait.t_ssp_s"``); :func:`set_dotted` parses command-line text by the field's type.
- :func:`load_toml` / :func:`load_file`, :func:`dumps` (canonical JSON, sorted keys) and
  :func:`config_hash` (first 16 hex digits of its SHA-256: the identity of a run's settings).

Values are normalised on the way in (an ``int`` for a ``float`` field becomes a ``float``, a list
for a tuple field a tuple), so equal settings always give the same :func:`dumps` text and hash.

Length: one concept (the type-directed conversion of a tree) in about 400 lines; splitting the
converter from the dotted-key walk would put one private type table in two modules.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import tomllib
import types
import typing
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np

from hlip.errors import ConfigError, InvalidParameter

__all__ = [
    "config_hash",
    "dumps",
    "from_dict",
    "get_dotted",
    "keys",
    "load_file",
    "load_toml",
    "set_dotted",
    "to_dict",
]

T = TypeVar("T")
_NONE_WORDS = ("none", "null")
_TRUE_WORDS = ("true", "yes", "on", "1")
_FALSE_WORDS = ("false", "no", "off", "0")
_REAL = (int, float, np.integer, np.floating)


# --- type introspection -------------------------------------------------------------------------


@cache
def _hints(cls: Any) -> dict[str, Any]:
    """The init fields of dataclass ``cls`` and their resolved annotations, in declaration order."""
    resolved = typing.get_type_hints(cls)
    return {f.name: resolved[f.name] for f in dataclasses.fields(cls) if f.init}


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _optional_inner(tp: Any) -> Any | None:
    """``X`` for ``X | None`` (or ``Optional[X]``), else None."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == len(typing.get_args(tp)) - 1 and len(args) == 1:
            return args[0]
        raise TypeError(f"config fields support only 'X | None' unions, not {tp!r}")
    return None


def _node_type(tp: Any) -> type | None:
    """The dataclass of a nested-node field (``Node`` or ``Node | None``), else None."""
    inner = _optional_inner(tp)
    tp = inner if inner is not None else tp
    return tp if _is_dataclass_type(tp) else None


def _describe(tp: Any) -> str:
    """What a value of type ``tp`` must be, for error messages."""
    inner = _optional_inner(tp)
    if inner is not None:
        return f"{_describe(inner)} or null"
    origin = typing.get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of ({_describe(args[0])})"
        return f"a list of {len(args)} items ({', '.join(_describe(a) for a in args)})"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return "one of " + ", ".join(repr(m.value) for m in tp)
    if _is_dataclass_type(tp):
        return f"a table with keys {', '.join(_hints(tp))}"
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    if tp in names:
        return names[tp]
    raise TypeError(f"unsupported config field type {tp!r}")


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


# --- values in: plain data -> typed values ---------------------------------------------------------


def _bad(key: str, value: Any, tp: Any) -> ConfigError:
    return ConfigError(key, value, _describe(tp))


def _convert(tp: Any, value: Any, key: str, base: Any = None) -> Any:
    """``value`` (plain data: TOML/JSON/Python) as a value of type ``tp``; ``base`` is the current
    value of a nested node (missing keys of a table keep it)."""
    inner = _optional_inner(tp)
    if inner is not None:
        if value is None or _is_dataclass_type(inner):
            return None if value is None else _convert(inner, value, key, base)
        try:
            return _convert(inner, value, key, base)
        except ConfigError as exc:
            raise _bad(key, value, tp) from exc
    origin = typing.get_origin(tp)
    if origin is Literal:
        for choice in typing.get_args(tp):
            if type(value) is type(choice) and value == choice:
                return choice
        raise _bad(key, value, tp)
    if origin is tuple:
        return _convert_tuple(tp, value, key)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        for member in tp:
            if value is member or (type(value) is type(member.value) and value == member.value):
                return member
        raise _bad(key, value, tp)
    if _is_dataclass_type(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise _bad(key, value, tp)
        return _from_mapping(tp, value, key, base)
    if tp is bool:
        if isinstance(value, bool | np.bool_):
            return bool(value)
        raise _bad(key, value, tp)
    if tp is int:
        if isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_):
            return int(value)
        raise _bad(key, value, tp)
    if tp is float:
        if isinstance(value, _REAL) and not isinstance(value, bool | np.bool_):
            return float(value)
        raise _bad(key, value, tp)
    if tp is str:
        if isinstance(value, str):
            return value
        raise _bad(key, value, tp)
    raise TypeError(f"unsupported config field type {tp!r} at {key!r}")


def _convert_tuple(tp: Any, value: Any, key: str) -> tuple[Any, ...]:
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence | np.ndarray):
        raise _bad(key, value, tp)
    items = list(value)
    args = typing.get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis:
        elem_types = [args[0]] * len(items)
    elif len(items) != len(args):
        raise _bad(key, value, tp)
    else:
        elem_types = list(args)
    out = []
    for i, (et, item) in enumerate(zip(elem_types, items, strict=True)):
        try:
            out.append(_convert(et, item, f"{key}[{i}]"))
        except ConfigError as exc:
            if _is_dataclass_type(et):
                raise
            raise _bad(key, value, tp) from exc
    return tuple(out)


def _construct(cls: type[T], kwargs: dict[str, Any], prefix: str) -> T:
    """``cls(**kwargs)`` with its ``__post_init__`` errors re-raised under their dotted key."""
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except InvalidParameter as exc:
        raise ConfigError(_join(prefix, exc.name), exc.value, exc.valid) from exc
    except (TypeError, ValueError) as exc:
        where = prefix or cls.__name__
        raise ConfigError(where, None, "", message=f"invalid config {where!r}: {exc}") from exc


def _from_mapping(cls: Any, data: Mapping[str, Any], prefix: str, base: Any) -> Any:
    hints = _hints(cls)
    for name in data:
        _field(cls, str(name), prefix)
    kwargs: dict[str, Any] = {}
    for name, tp in hints.items():
        current = getattr(base, name) if base is not None else None
        if name in data:
            kwargs[name] = _convert(tp, data[name], _join(prefix, name), current)
        elif base is not None:
            kwargs[name] = current
    return _construct(cls, kwargs, prefix)


def from_dict(cls: type[T], data: Mapping[str, Any], *, base: T | None = None) -> T:
    """Build the tree ``cls`` from plain data (e.g. a parsed TOML or JSON file).

    Keys absent from ``data`` take ``base``'s values, or the dataclass defaults without ``base``;
    a nested table updates only the keys it names. Raises :class:`~hlip.errors.ConfigError` for an
    unknown key (naming it and the valid keys), a wrong type or a value outside the choices, or a
    value rejected by a node's ``__post_init__`` (under its dotted key).
    """
    if not _is_dataclass_type(cls):
        raise TypeError(f"from_dict needs a dataclass type, not {cls!r}")
    if not isinstance(data, Mapping):
        raise ConfigError(cls.__name__, data, _describe(cls))
    out: T = _from_mapping(cls, data, "", base)
    return out


# --- values out ----------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {name: _plain(getattr(value, name)) for name in _hints(type(value))}
    if isinstance(value, enum.Enum):
        return _plain(value.value)
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def to_dict(cfg: Any) -> dict[str, Any]:
    """The tree ``cfg`` as a JSON-able plain dict (tuples -> lists, enums -> their values)."""
    if not (dataclasses.is_dataclass(cfg) and not isinstance(cfg, type)):
        raise TypeError(f"to_dict needs a dataclass instance, not {cfg!r}")
    out: dict[str, Any] = _plain(cfg)
    return out


def dumps(cfg: Any, *, indent: int | None = None) -> str:
    """Canonical JSON of ``cfg`` (sorted keys; compact unless ``indent``): equal trees, equal text."""
    separators = (",", ":") if indent is None else (",", ": ")
    return json.dumps(to_dict(cfg), sort_keys=True, separators=separators, indent=indent)


def config_hash(cfg: Any) -> str:
    """First 16 hex digits of the SHA-256 of :func:`dumps` (the identity of a run's settings)."""
    return hashlib.sha256(dumps(cfg).encode()).hexdigest()[:16]


# --- dotted keys ---------------------------------------------------------------------------------


def keys(cls_or_cfg: Any) -> list[str]:
    """Every leaf dotted key of a tree (class or instance), in declaration order; a tuple of nodes
    (e.g. a list of pushes) is one leaf."""
    cls = cls_or_cfg if isinstance(cls_or_cfg, type) else type(cls_or_cfg)
    out: list[str] = []
    for name, tp in _hints(cls).items():
        node = _node_type(tp)
        out.extend([f"{name}.{k}" for k in keys(node)] if node is not None else [name])
    return out


def _field(cls: type, name: str, prefix: str) -> Any:
    hints = _hints(cls)
    if name not in hints:
        where = f" of {prefix!r}" if prefix else ""
        raise ConfigError(
            _join(prefix, name),
            None,
            "",
            message=f"unknown config key {_join(prefix, name)!r}: valid keys{where} are {', '.join(hints)}",
        )
    return hints[name]


def get_dotted(cfg: Any, key: str) -> Any:
    """The value at dotted ``key`` of tree ``cfg`` (a node for a non-leaf key)."""
    node, prefix = cfg, ""
    for name in key.split("."):
        if node is None:
            raise ConfigError(prefix, None, "", message=f"config key {prefix!r} is null: it has no {name!r}")
        _field(type(node), name, prefix)
        node, prefix = getattr(node, name), _join(prefix, name)
    return node


def _split_list(text: str) -> list[str]:
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    return [] if not body.strip() else [p.strip() for p in body.split(",")]


def _parse(tp: Any, text: str, key: str) -> Any:
    """Command-line ``text`` as plain data for a field of type ``tp`` (then checked by _convert)."""
    inner = _optional_inner(tp)
    if inner is not None:
        return None if text.strip().lower() in _NONE_WORDS else _parse(inner, text, key)
    origin = typing.get_origin(tp)
    if tp is str:
        return text
    if tp is bool:
        word = text.strip().lower()
        if word in _TRUE_WORDS or word in _FALSE_WORDS:
            return word in _TRUE_WORDS
        raise _bad(key, text, tp)
    if tp is int:
        try:
            return int(text.strip())
        except ValueError:
            raise _bad(key, text, tp) from None
    if tp is float:
        try:
            return float(text.strip())
        except ValueError:
            raise _bad(key, text, tp) from None
    if origin is Literal or (isinstance(tp, type) and issubclass(tp, enum.Enum)):
        choices = typing.get_args(tp) if origin is Literal else [m.value for m in tp]
        for choice in choices:
            if str(choice) == text.strip():
                return choice
        if origin is not Literal:
            for member in tp:
                if member.name == text.strip():
                    return member.value
        raise _bad(key, text, tp)
    if origin is tuple:
        args = typing.get_args(tp)
        if any(_is_dataclass_type(a) for a in args):
            return _parse_json(tp, text, key)
        parts = _split_list(text)
        elem_types = [args[0]] * len(parts) if len(args) == 2 and args[1] is Ellipsis else list(args)
        if len(elem_types) != len(parts):
            raise _bad(key, text, tp)
        try:
            return [_parse(et, p, key) for et, p in zip(elem_types, parts, strict=True)]
        except ConfigError:
            raise _bad(key, text, tp) from None
    if _is_dataclass_type(tp):
        return _parse_json(tp, text, key)
    raise TypeError(f"unsupported config field type {tp!r} at {key!r}")


def _parse_json(tp: Any, text: str, key: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        raise ConfigError(key, text, f"JSON text of {_describe(tp)}") from None


def _set(node: Any, cls: type, parts: list[str], value: Any, prefix: str) -> Any:
    name, rest = parts[0], parts[1:]
    tp = _field(cls, name, prefix)
    key = _join(prefix, name)
    current = getattr(node, name)
    if rest:
        child_cls = _node_type(tp)
        if child_cls is None:
            message = f"config key {key!r} is a leaf: it has no {rest[0]!r}"
            raise ConfigError(key, current, "", message=message)
        child = current if current is not None else _construct(child_cls, {}, key)
        new = _set(child, child_cls, rest, value, key)
    else:
        data = _parse(tp, value, key) if isinstance(value, str) else value
        new = _convert(tp, data, key, current)
    return _construct(cls, {n: (new if n == name else getattr(node, n)) for n in _hints(cls)}, prefix)


def set_dotted(cfg: T, key: str, value: Any) -> T:
    """A copy of ``cfg`` with the leaf (or node) at dotted ``key`` replaced by ``value``.

    A string is parsed by the field's type: ``"1e-3"`` (float), ``"true"``/``"false"`` (bool, also
    yes/no, on/off, 1/0), ``"0.2,0"`` or ``"[0.2, 0]"`` (tuple), a Literal's choice or an Enum's name
    or value, ``"none"``/``"null"`` (None, for ``X | None``), JSON text (a node or a tuple of nodes).
    A table (mapping or JSON object) for a node updates only the keys it names, as in
    :func:`from_dict` with ``base``. Setting below a null node fills it with its defaults first.
    """
    if not key or any(not p for p in key.split(".")):
        raise ConfigError("key", key, "a dotted config key such as " + repr(keys(cfg)[0]))
    out: T = _set(cfg, type(cfg), key.split("."), value, "")
    return out


# --- files ---------------------------------------------------------------------------------------


def load_toml(path: str | Path) -> dict[str, Any]:
    """The tables of a TOML file as a plain dict."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise ConfigError("config file", str(p), f"a readable file ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("config file", str(p), f"valid TOML ({exc})") from None


def load_file(path: str | Path) -> dict[str, Any]:
    """A TOML (``.toml``) or JSON (``.json``, one object) config file as a plain dict."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".toml":
        return load_toml(p)
    if suffix != ".json":
        raise ConfigError("config file", str(p), "a .toml or .json file")
    try:
        data = json.loads(p.read_text())
    except OSError as exc:
        raise ConfigError("config file", str(p), f"a readable file ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ConfigError("config file", str(p), f"valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError("config file", str(p), "a JSON object at the top level")
    return data
