"""The global planner's configuration: the YAML equals the defaults, bad values are errors."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from ommp_ros1.config import from_dict, load_yaml
from ommp_ros1.errors import ConfigError
from ommp_ros1.global_planner import GlobalPlannerConfig

ROOT = Path(__file__).resolve().parents[3]


def test_yaml_file_equals_the_defaults():
    cfg = from_dict(GlobalPlannerConfig, load_yaml(ROOT / "config" / "global_planner.yaml"), "gp")
    assert cfg == GlobalPlannerConfig()


@pytest.mark.parametrize("data, match", [
    ({"ags": {"ordr": 2}}, r"unknown key\(s\) ordr"),
    ({"ags": {"order": 0}}, "order must be >= 1"),
    ({"fit": {"sample_spacing_m": 0.1}}, "sample_spacing_m"),
    ({"replan": {"mode": "open"}}, "mode must be one of penalty, closed"),
    ({"robot_radius_m": -1.0}, "robot_radius_m"),
    ({"ags": {"coarsen": 9}}, "coarsen"),
    ({"start_escape_depth_m": -0.1}, "start_escape_depth_m must be finite and >= 0"),
    ({"start_escape_depth_m": float("nan")}, "start_escape_depth_m"),
])
def test_bad_values_are_config_errors(data, match):
    with pytest.raises(ConfigError, match=match):
        from_dict(GlobalPlannerConfig, data, "global_planner")


def test_core_never_imports_ros():
    package = ROOT / "src" / "ommp_ros1" / "global_planner"
    for path in package.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                top = name.split(".")[0]
                assert top not in ("rospy", "tf", "tf2_ros") and not top.endswith("_msgs"), path
