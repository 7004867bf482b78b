"""Package-wide rules: the core imports no ROS; the shipped maps are what the generators make."""
from __future__ import annotations

import ast
from pathlib import Path

import ommp_ros1
from ommp_ros1 import scenario_gen

SRC = Path(ommp_ros1.__file__).resolve().parent
ROS_MODULES = ("rospy", "rosbag", "roslib", "rostest", "tf", "tf2_ros", "actionlib", "genpy")


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def test_core_never_imports_ros():
    offenders = []
    for path in SRC.rglob("*.py"):
        if "ros" in path.relative_to(SRC).parts[:1]:
            continue
        for name in _imports(path):
            top = name.split(".")[0]
            if top in ROS_MODULES or top.endswith("_msgs") or name.startswith("ommp_ros1.msg"):
                offenders.append(f"{path.relative_to(SRC)} imports {name}")
    assert offenders == []


def test_shipped_maps_match_their_generators(tmp_path):
    scenario_gen.generate(tmp_path)
    shipped = SRC.parents[1] / "maps"
    for made in sorted(tmp_path.iterdir()):
        assert made.read_bytes() == (shipped / made.name).read_bytes(), made.name
