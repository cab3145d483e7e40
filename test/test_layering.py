"""The package's layering, enforced: which subpackage may import which (README "Where things live").

Only ``crossmodal_ros/ros/`` may import rclpy or ROS message packages (pure core, thin shell), and
the core stays numpy-only (no torch), so the node's preprocessing can be tested without either.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "crossmodal_ros"
ROS_MODULES = {"rclpy", "rosgraph_msgs", "builtin_interfaces", "rcl_interfaces", "launch", "launch_ros",
               "ament_index_python"}

#: subpackage -> the project subpackages it may import (itself always included).
ALLOWED_IMPORTS: dict[str, set[str]] = {
    "core": set(),
    "networks": {"core"},
    "inference": {"core", "networks"},
    "data": {"core"},
    "sim": {"core", "data"},
    "metrics": {"core"},
    "viz": {"core", "metrics"},
    "training": {"core", "networks", "inference", "data", "metrics"},
    "offline": {"core", "data", "inference", "metrics"},
    "tools": {"core", "networks", "inference", "data", "sim", "metrics", "viz", "training", "offline"},
    "ros": {"core", "networks", "inference", "data", "sim", "metrics", "viz", "offline"},
}
#: subpackage -> third-party top-level modules it must not import.
FORBIDDEN_THIRD_PARTY: dict[str, set[str]] = {"core": {"torch"}}
#: the one subpackage that may talk ROS; ``ament_index_python`` is also allowed where the
#: shipped models are located (it is optional at run time and imported lazily there).
ROS_SHELL = "ros"
AMENT_INDEX_USERS = {"inference/predictor_loading.py"}


def is_ros(module: str) -> bool:
    top = module.split(".")[0]
    return top in ROS_MODULES or top.endswith("_msgs") or top.endswith("_srvs")


def imported_modules(path: Path) -> list[str]:
    """Absolute module names imported anywhere in ``path`` (including inside functions)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append(node.module)
    return found


def violations(package: Path = PACKAGE) -> list[str]:
    """``"<file>: imports <module> (<why>)"`` for every import the tables forbid."""
    out = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package)
        if len(rel.parts) < 2:
            continue
        sub = rel.parts[0]
        allowed = ALLOWED_IMPORTS.get(sub)
        if allowed is None:
            out.append(f"{rel}: subpackage '{sub}' is missing from ALLOWED_IMPORTS")
            continue
        for module in imported_modules(path):
            parts = module.split(".")
            if parts[0] == package.name and len(parts) > 1 and parts[1] not in allowed | {sub}:
                out.append(f"{rel}: imports {module} ('{sub}' may import {sorted(allowed)})")
            elif is_ros(module) and sub != ROS_SHELL and not (
                    parts[0] == "ament_index_python" and "/".join(rel.parts) in AMENT_INDEX_USERS):
                out.append(f"{rel}: imports {module} (only crossmodal_ros/{ROS_SHELL}/ may import ROS)")
            elif parts[0] in FORBIDDEN_THIRD_PARTY.get(sub, set()):
                out.append(f"{rel}: imports {module} ('{sub}' must not import {parts[0]})")
    return out


def test_every_import_follows_the_layering_table():
    assert violations() == []


def test_the_checker_names_the_offending_file_and_import(tmp_path):
    pkg = tmp_path / "crossmodal_ros"
    (pkg / "core").mkdir(parents=True)
    (pkg / "core" / "bad.py").write_text(
        "import numpy\nimport torch\nfrom sensor_msgs.msg import Image\n\n\ndef f():\n"
        "    from crossmodal_ros.training.loop import train\n")
    assert violations(pkg) == [
        "core/bad.py: imports torch ('core' must not import torch)",
        "core/bad.py: imports sensor_msgs.msg (only crossmodal_ros/ros/ may import ROS)",
        "core/bad.py: imports crossmodal_ros.training.loop ('core' may import [])",
    ]


def test_a_new_subpackage_must_be_added_to_the_table(tmp_path):
    (tmp_path / "crossmodal_ros" / "extras").mkdir(parents=True)
    (tmp_path / "crossmodal_ros" / "extras" / "thing.py").write_text("x = 1\n")
    assert violations(tmp_path / "crossmodal_ros") == [
        "extras/thing.py: subpackage 'extras' is missing from ALLOWED_IMPORTS"]
