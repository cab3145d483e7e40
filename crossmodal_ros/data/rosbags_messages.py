"""Build ``rosbags`` message objects with every field defaulted (rosbags classes have no defaults)."""

from __future__ import annotations

import numpy as np
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

_BASE_DEFAULTS = {"string": "", "bool": False, "float32": 0.0, "float64": 0.0}
_NUMPY = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
          "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
          "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64}
_TYPESTORE: Typestore | None = None


def jazzy_typestore() -> Typestore:
    """The ROS 2 Jazzy typestore, created once."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def _default(ts: Typestore, node) -> object:
    kind, detail = node
    kind = int(kind)
    if kind == 1:  # BASE
        name = detail[0]
        return _BASE_DEFAULTS.get(name, 0)
    if kind == 2:  # NAME
        return default_message(ts, detail)
    inner, size = detail
    if int(inner[0]) == 1 and inner[1][0] in _NUMPY:
        return np.zeros(size if kind == 3 else 0, dtype=_NUMPY[inner[1][0]])
    return [_default(ts, inner) for _ in range(size)] if kind == 3 else []


def default_message(ts: Typestore, msgtype: str, **fields):
    """An instance of ``msgtype`` with zero/empty defaults, then ``fields`` applied."""
    cls = ts.types[msgtype]
    values = {name: _default(ts, node) for name, node in ts.fielddefs[msgtype][1]}
    unknown = set(fields) - set(values)
    if unknown:
        raise KeyError(f"{msgtype} has no field(s) {sorted(unknown)}")
    values.update(fields)
    return cls(**values)
