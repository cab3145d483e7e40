"""package.xml declares the ROS packages the code imports, and nothing that nothing imports."""

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Top-level modules that are ROS packages (rosdep keys equal to the module name).
ROS_PACKAGES = ("rclpy", "launch", "launch_ros", "ament_index_python")


def imported_modules() -> set[str]:
    out = set()
    for path in [*(ROOT / "crossmodal_ros").rglob("*.py"), *(ROOT / "launch").glob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                out |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                out.add(node.module.split(".")[0])
    return out


def exec_depends() -> set[str]:
    return {e.text for e in ET.parse(ROOT / "package.xml").getroot().iter("exec_depend")}


def test_every_imported_ros_package_is_declared():
    ros = {m for m in imported_modules() if m in ROS_PACKAGES or m.endswith(("_msgs", "_interfaces"))}
    ros -= {"autoware_perception_msgs", "vision_msgs"}  # optional tracks types, imported only when configured
    missing = sorted(ros - exec_depends())
    assert not missing, f"imported but not in package.xml: {missing}"


def test_psutil_is_not_declared_since_nothing_imports_it():
    assert "psutil" not in imported_modules()
    assert "python3-psutil" not in exec_depends()
