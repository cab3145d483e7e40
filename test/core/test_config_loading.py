from dataclasses import dataclass, field

import pytest

from crossmodal_ros.core.config_loading import ConfigError, apply_overrides, flatten_dotted, unflatten_dotted


@dataclass(frozen=True)
class Inner:
    b: int = 1
    xyz: tuple[float, ...] = (1.0, 2.0, 3.0)


@dataclass(frozen=True)
class Outer:
    a: str = "x"
    inner: Inner = field(default_factory=Inner)


def test_flatten_a_dataclass_names_leaves_by_dotted_path():
    assert flatten_dotted(Outer()) == {"a": "x", "inner.b": 1, "inner.xyz": (1.0, 2.0, 3.0)}


def test_flatten_a_dict_descends_nested_dicts_only():
    assert flatten_dotted({"a": {"b": {"c": 3}, "d": [1, {"e": 2}]}}) == {"a.b.c": 3, "a.d": [1, {"e": 2}]}


def test_unflatten_inverts_flatten():
    tree = {"a": {"b": {"c": 3}, "d": 4}, "e": 5}
    assert unflatten_dotted(flatten_dotted(tree)) == tree


def test_unflatten_into_an_existing_dict_keeps_its_other_keys():
    data = {"a": {"keep": 1}}
    assert unflatten_dotted({"a.new": 2}, into=data) is data
    assert data == {"a": {"keep": 1, "new": 2}}


def test_overrides_are_yaml_parsed_and_nested():
    assert apply_overrides({"a": {"b": 1}}, ["a.c=[1, 2]", "d=true"]) == {"a": {"b": 1, "c": [1, 2]}, "d": True}


def test_an_override_without_equals_is_rejected():
    with pytest.raises(ConfigError, match="not key=value"):
        apply_overrides({}, ["a.b"])
