"""Frozen-dataclass configs from YAML/dicts with unknown keys rejected."""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

C = TypeVar("C")


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names the key."""


def config_from_dict(cls: type[C], data: dict[str, Any] | None, where: str = "") -> C:
    """Build dataclass ``cls`` from ``data``; nested dataclass fields take nested dicts.

    Unknown keys raise ``ConfigError``; tuples are converted from lists.
    """
    data = dict(data or {})
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"unknown key(s) {unknown} in {where or cls.__name__}; known: {sorted(names)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name not in data:
            continue
        value = data[f.name]
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint) and isinstance(value, dict):
            value = config_from_dict(hint, value, where=f"{where}.{f.name}" if where else f.name)
        elif typing.get_origin(hint) is tuple and isinstance(value, list):
            value = tuple(value)
        kwargs[f.name] = value
    return cls(**kwargs)


def config_to_dict(config: Any) -> dict[str, Any]:
    """Plain nested dict (lists for tuples) of a dataclass config, for YAML and checkpoints."""

    def plain(v):
        if isinstance(v, tuple):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v

    return plain(dataclasses.asdict(config))


def flatten_dotted(tree: Any, prefix: str = "") -> dict[str, Any]:
    """``{dotted key: leaf}`` of a nested dict or dataclass: ``{"a": {"b": 1}}`` -> ``{"a.b": 1}``.

    Nested dicts and dataclass instances are descended into; anything else is a leaf.
    """
    def nested(v) -> bool:
        return isinstance(v, dict) or (dataclasses.is_dataclass(v) and not isinstance(v, type))

    items = tree if isinstance(tree, dict) else {f.name: getattr(tree, f.name) for f in dataclasses.fields(tree)}
    out: dict[str, Any] = {}
    for k, v in items.items():
        key = f"{prefix}{k}"
        if nested(v):
            out.update(flatten_dotted(v, key + "."))
        else:
            out[key] = v
    return out


def unflatten_dotted(values: dict[str, Any], into: dict | None = None) -> dict:
    """Nested dict from ``{dotted key: value}`` (the inverse of ``flatten_dotted`` on dicts),
    set into ``into`` (modified and returned) when given."""
    out: dict = {} if into is None else into
    for key, value in values.items():
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def apply_overrides(data: dict, overrides: list[str] | None) -> dict:
    """Set ``key.sub=value`` overrides (values parsed as YAML) into the nested dict ``data``."""
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"override {item!r} is not key=value")
        key, raw = item.split("=", 1)
        unflatten_dotted({key: yaml.safe_load(raw)}, into=data)
    return data


#: The key naming the YAML file a config file extends (a path relative to the file).
BASE_KEY = "base"


def deep_merge(base: dict, over: dict) -> dict:
    """``base`` with ``over``'s values set into it, nested dicts merged key by key (a new dict)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def read_yaml_tree(path: str | Path, _seen: tuple[Path, ...] = ()) -> dict:
    """The nested dict of a YAML config file. A file with a top-level ``base: OTHER.yaml`` (relative
    to the file) is that file's tree with this file's values set into it, nested sections merged
    key by key; bases may have bases. A cycle raises ``ConfigError``."""
    path = Path(path).resolve()
    if path in _seen:
        raise ConfigError(f"{BASE_KEY!r} cycle: {' -> '.join(str(p) for p in (*_seen, path))}")
    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a config file holds a mapping, not {type(data).__name__}")
    base = data.pop(BASE_KEY, None)
    if base is None:
        return data
    return deep_merge(read_yaml_tree(path.parent / str(base), (*_seen, path)), data)


def load_yaml_config(cls: type[C], path: str | Path, overrides: list[str] | None = None) -> C:
    """Load ``cls`` from a YAML file (:func:`read_yaml_tree`: a ``base:`` file first), then apply
    ``key.sub=value`` overrides (YAML-parsed values)."""
    return config_from_dict(cls, apply_overrides(read_yaml_tree(path), overrides), where=str(path))
