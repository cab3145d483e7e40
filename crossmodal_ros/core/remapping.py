"""Topic remapping of recordings, with ROS remapping's meaning (``FROM:=TO``).

The node subscribes to fixed names (``core.input_kinds.DEFAULT_TOPICS``) that users rename by
remapping: ``--ros-args -r /sensing/lidar/points:=/my/points`` makes the node read its LiDAR
from ``/my/points``. The offline tools that read a recording take the same rule as
``--remap /sensing/lidar/points:=/my/points``: the node's ``/sensing/lidar/points`` is
``/my/points`` in this recording. As in ROS, a name that a rule renames away is not read under
its old name (the recording's own ``/sensing/lidar/points``, if any, is ignored), and names no
rule mentions are read as they are.

A remapping is a ``dict`` node topic (FROM) -> recording topic (TO).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS


def parse_remap(spec: str) -> tuple[str, str]:
    """``FROM:=TO`` -> ``(FROM, TO)``: both non-empty names without blanks. Raises ValueError."""
    source, sep, target = spec.partition(":=")
    if not sep or not source or not target or any(c.isspace() for c in spec) or ":=" in target:
        raise ValueError(f"remap {spec!r}: expected FROM:=TO (the node's topic := the recording's topic, "
                         "e.g. /sensing/lidar/points:=/my/points)")
    return source, target


def parse_remaps(specs: Iterable[str]) -> dict[str, str]:
    """Node topic -> recording topic of ``--remap`` specs; a FROM given twice, or two FROMs
    onto one TO, is an error (ValueError)."""
    remaps: dict[str, str] = {}
    for spec in specs:
        source, target = parse_remap(spec)
        if source in remaps:
            raise ValueError(f"remap {spec!r}: {source} is already remapped to {remaps[source]}")
        if target in remaps.values():
            other = next(s for s, t in remaps.items() if t == target)
            raise ValueError(f"remap {spec!r}: {other} is already read from {target}")
        remaps[source] = target
    return remaps


def node_topic(remaps: Mapping[str, str], recording_topic: str) -> str | None:
    """The name the node reads ``recording_topic`` as under ``remaps``: the FROM of the rule whose
    TO it is; else itself, unless a rule renames that name away (then None: not read)."""
    for source, target in remaps.items():
        if target == recording_topic:
            return source
    return None if recording_topic in remaps else recording_topic


def input_topics(remaps: Mapping[str, str] | None = None, topics: Mapping[str, str] = DEFAULT_TOPICS
                 ) -> dict[str, str]:
    """Input kind -> the recording topic it is read from (``topics``: the node's names).

    Raises ValueError for a rule whose FROM is none of ``topics`` (a typo would read nothing)."""
    remaps = remaps or {}
    unknown = sorted(set(remaps) - set(topics.values()))
    if unknown:
        raise ValueError(f"remap of {', '.join(unknown)}: not an input of the node "
                         f"(inputs: {', '.join(topics.values())})")
    return {kind: remaps.get(name, name) for kind, name in topics.items()}


def parse_input_remaps(specs: Iterable[str]) -> dict[str, str]:
    """``parse_remaps`` for a tool that reads the node's inputs: every FROM must be an input's
    topic (ValueError otherwise, before any bag is opened)."""
    remaps = parse_remaps(specs)
    input_topics(remaps)
    return remaps


#: The ``--remap`` option's help, one text for every tool that reads recordings.
REMAP_HELP = ("read the node's topic FROM from the recording's topic TO, as the node's --ros-args -r FROM:=TO "
              "(e.g. /sensing/lidar/points:=/my/points: the LiDAR is on /my/points); repeatable")
