"""Typed, validated configs: frozen dataclasses read from TOML.

Every field carries a docstring and, where it has one, a range in its metadata. Loading checks
unknown keys, types and ranges and raises :class:`ConfigError` naming the key and the file, so a
typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from altruism_mj.errors import ConfigError

T = TypeVar("T")


def setting(
    default: Any,
    doc: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A config field with its documentation and allowed range (inclusive unless lo_open)."""
    metadata = {"doc": doc, "lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices}
    if isinstance(default, (dict, list)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _check_number(value: Any, key: str, source: str, integer: bool) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"{source}: '{key}' must be {kind}, got {value!r}")
    if integer and not isinstance(value, int):
        raise ConfigError(f"{source}: '{key}' must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{source}: '{key}' must be finite, got {value!r}")
    return value


def _check_range(value: Any, key: str, source: str, meta: Mapping[str, Any]) -> None:
    values = value if isinstance(value, tuple) else (value,)
    lo, hi, lo_open = meta.get("lo"), meta.get("hi"), meta.get("lo_open", False)
    for v in values:
        if not isinstance(v, (int, float)):
            continue
        if lo is not None and (v <= lo if lo_open else v < lo):
            bound = f"> {lo}" if lo_open else f">= {lo}"
            raise ConfigError(f"{source}: '{key}' = {value!r} is out of range (must be {bound})")
        if hi is not None and v > hi:
            raise ConfigError(f"{source}: '{key}' = {value!r} is out of range (must be <= {hi})")
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{source}: '{key}' = {value!r} is not one of {', '.join(choices)}")


def _convert(value: Any, tp: Any, key: str, source: str, base: Any = None) -> Any:
    origin = typing.get_origin(tp)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: '{key}' must be a table, got {value!r}")
        return from_mapping(tp, value, source, prefix=f"{key}.", base=base)
    if tp is float:
        return float(_check_number(value, key, source, integer=False))
    if tp is int:
        return int(_check_number(value, key, source, integer=True))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{source}: '{key}' must be true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{source}: '{key}' must be a string, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{source}: '{key}' must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]", source) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{source}: '{key}' must have {len(args)} items, got {len(value)}")
        return tuple(
            _convert(v, a, f"{key}[{i}]", source)
            for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if origin is dict:
        _, value_type = typing.get_args(tp)
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: '{key}' must be a table, got {value!r}")
        return {str(k): _convert(v, value_type, f"{key}.{k}", source) for k, v in value.items()}
    if origin in (types.UnionType, typing.Union):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _convert(value, members[0], key, source)
    raise ConfigError(f"{source}: '{key}' has unsupported type {_type_name(tp)}")


def _field_default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def from_mapping(
    cls: type[T], data: Mapping[str, Any], source: str, prefix: str = "", base: Any = None
) -> T:
    """Build ``cls`` from a mapping, rejecting unknown keys, wrong types and out-of-range values.

    Keys missing from ``data`` keep the values of ``base`` (default: the class defaults), so a
    table that sets one key of a section, e.g. ``[ga] population = 4``, keeps the section's
    other values, including those that the enclosing config's default gives it.
    """
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        known = ", ".join(sorted(fields))
        raise ConfigError(f"{source}: unknown key '{prefix}{unknown[0]}' (known keys: {known})")
    kwargs: dict[str, Any] = {}
    if base is not None:
        kwargs = {name: getattr(base, name) for name in fields}
    for name, value in data.items():
        key = f"{prefix}{name}"
        inner_base = kwargs.get(name)
        if inner_base is None and dataclasses.is_dataclass(hints[name]):
            inner_base = _field_default(fields[name])
        converted = _convert(value, hints[name], key, source, base=inner_base)
        _check_range(converted, key, source, fields[name].metadata)
        kwargs[name] = converted
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: {prefix.rstrip('.') or cls.__name__}: {exc}") from None
    validate = getattr(obj, "validate", None)
    if validate is not None:
        try:
            validate()
        except ValueError as exc:
            section = f"[{prefix.rstrip('.')}] " if prefix else ""
            raise ConfigError(f"{source}: {section}{exc}") from None
    return obj


def to_dict(obj: Any) -> Any:
    """A TOML/JSON-friendly dict of a config dataclass (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning a missing file or a syntax error into one clear line."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"config path is a directory, not a file: {path}") from None
    except PermissionError:
        raise ConfigError(f"config file is not readable: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: malformed TOML: not UTF-8 text") from None


def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``section.key=value``; the value is read as a TOML value (numbers, bools, lists)."""
    if "=" not in text:
        raise ConfigError(f"--set '{text}': expected section.key=value")
    dotted, raw = text.split("=", 1)
    path = [p.strip() for p in dotted.strip().split(".")]
    if not all(path):
        raise ConfigError(f"--set '{text}': empty key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word is a string; type checks then name the key
    return path, value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with ``--set`` overrides applied."""
    import copy

    result = copy.deepcopy(data)
    for text in overrides:
        path, value = parse_override(text)
        node = result
        for part in path[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"--set '{text}': '{part}' is not a table")
            node = child
        node[path[-1]] = value
    return result


def describe(cls: type) -> list[tuple[str, str, Any]]:
    """(name, doc, default) for each field: used to document configs."""
    out = []
    for f in dataclasses.fields(cls):
        default = f.default if f.default_factory is dataclasses.MISSING else f.default_factory()
        out.append((f.name, f.metadata.get("doc", ""), default))
    return out
