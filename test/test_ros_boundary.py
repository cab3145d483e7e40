"""Only crossmodal_ros/ros/ may import rclpy or ROS message packages (pure core, thin shell)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "crossmodal_ros"
ROS_MODULES = {"rclpy", "rosgraph_msgs", "builtin_interfaces", "rcl_interfaces", "launch", "launch_ros"}


def is_ros(module: str) -> bool:
    top = module.split(".")[0]
    return top in ROS_MODULES or top.endswith("_msgs") or top.endswith("_srvs")


def ros_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if is_ros(a.name)]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and is_ros(node.module):
            found.append(node.module)
    return found


def test_no_ros_imports_outside_the_ros_shell():
    offenders = {str(p.relative_to(PACKAGE.parent)): ros_imports(p) for p in PACKAGE.rglob("*.py")
                 if "ros" not in p.relative_to(PACKAGE).parts[:1]}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_the_checker_catches_an_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import numpy\nfrom sensor_msgs.msg import Image\nimport rclpy.node\n")
    assert ros_imports(bad) == ["sensor_msgs.msg", "rclpy.node"]
