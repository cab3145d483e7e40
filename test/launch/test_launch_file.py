"""The launch file parses, names a real executable and a shipped params file; runs when launch_ros exists."""

import ast
import configparser
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAUNCH = ROOT / "launch" / "crossmodal_predictor.launch.py"


def constants():
    tree = ast.parse(LAUNCH.read_text())
    return {t.id: n.value.value for n in tree.body if isinstance(n, ast.Assign)
            for t in n.targets if isinstance(t, ast.Name) and isinstance(n.value, ast.Constant)}


def test_launch_file_names_real_executable_and_files():
    c = constants()
    setup = (ROOT / "setup.py").read_text()
    assert re.search(rf'"{c["EXECUTABLE"]} = crossmodal_ros\.ros\.node:main"', setup)
    assert (ROOT / "config" / c["PARAMS_FILE"]).is_file()
    assert (ROOT / "config" / c["FASTDDS_PROFILE"]).is_file()
    assert c["PACKAGE"] == "crossmodal_ros"
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    assert "lib/crossmodal_ros" in cfg["install"]["install_scripts"]  # where ros2 run/launch look


@pytest.mark.skipif(importlib.util.find_spec("launch_ros") is None, reason="launch_ros is not installable from the package index")
def test_launch_description_builds():
    spec = importlib.util.spec_from_file_location("launch_file", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.generate_launch_description().entities


def test_launch_file_sets_no_environment_for_what_follows_it():
    tree = ast.parse(LAUNCH.read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} | \
            {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert "SetEnvironmentVariable" not in names


def node_environment():
    """``node_environment`` of the launch file, run without launch / launch_ros installed."""
    tree = ast.parse(LAUNCH.read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "node_environment")
    scope: dict = {}
    exec(compile(ast.Module(body=[fn], type_ignores=[]), str(LAUNCH), "exec"), scope)  # noqa: S102
    return scope["node_environment"]


def test_dds_settings_are_node_only_and_off_unless_asked():
    env = node_environment()
    assert env("", "false") == {}
    assert env("/x/profile.xml", "true") == {"FASTRTPS_DEFAULT_PROFILES_FILE": "/x/profile.xml",
                                             "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
