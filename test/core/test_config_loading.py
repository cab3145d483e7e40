from dataclasses import dataclass, field

import pytest

from crossmodal_ros.core.config_loading import (
    ConfigError,
    apply_overrides,
    flatten_dotted,
    load_yaml_config,
    unflatten_dotted,
)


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


def test_a_config_file_extends_its_base_section_by_section(tmp_path):
    (tmp_path / "root.yaml").write_text("a: root\ninner:\n  b: 2\n  xyz: [4.0, 5.0, 6.0]\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mid.yaml").write_text("base: ../root.yaml\ninner:\n  b: 3\n")
    (tmp_path / "leaf.yaml").write_text("base: sub/mid.yaml\na: leaf\n")
    assert load_yaml_config(Outer, tmp_path / "sub" / "mid.yaml") == Outer("root", Inner(3, (4.0, 5.0, 6.0)))
    assert load_yaml_config(Outer, tmp_path / "leaf.yaml", ["inner.b=7"]) == Outer("leaf", Inner(7, (4.0, 5.0, 6.0)))


def test_a_base_cycle_and_an_unknown_key_in_a_base_are_errors(tmp_path):
    (tmp_path / "one.yaml").write_text("base: two.yaml\n")
    (tmp_path / "two.yaml").write_text("base: one.yaml\n")
    with pytest.raises(ConfigError, match="cycle"):
        load_yaml_config(Outer, tmp_path / "one.yaml")
    (tmp_path / "bad.yaml").write_text("inner:\n  nope: 1\n")
    (tmp_path / "child.yaml").write_text("base: bad.yaml\na: y\n")
    with pytest.raises(ConfigError, match="nope"):
        load_yaml_config(Outer, tmp_path / "child.yaml")
