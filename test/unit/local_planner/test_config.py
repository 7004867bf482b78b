"""The shipped YAML equals the defaults; bad values are rejected with the culprit named."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ommp_ros1.config import from_dict, load_yaml
from ommp_ros1.errors import ConfigError
from ommp_ros1.local_planner.config import LocalPlannerConfig

YAML = Path(__file__).resolve().parents[3] / "config" / "local_planner.yaml"


def test_yaml_equals_defaults_but_turns_jit_on():
    shipped = from_dict(LocalPlannerConfig, load_yaml(YAML), "local_planner")
    assert shipped.solver.jit and not LocalPlannerConfig().solver.jit
    assert dataclasses.replace(shipped, solver=LocalPlannerConfig().solver) == LocalPlannerConfig()


def test_paper_values():
    cfg = LocalPlannerConfig()
    assert (cfg.horizon.matching_points, cfg.horizon.solve_hz, cfg.horizon.control_hz) == (15, 20.0, 200.0)
    assert (cfg.limits.wheel_speed_mps, cfg.limits.wheel_accel_mps2) == (2.0, 1.5)
    assert (cfg.model.axle_track_m, cfg.model.wheel_radius_m) == (0.45, 0.0875)


@pytest.mark.parametrize("data, match", [
    ({"barrier": {"gama": 0.5}}, "local_planner.barrier: unknown key"),
    ({"barrier": {"gamma": 1.5}}, "gamma"),
    ({"barrier": {"hard_radius_m": 9.0}}, "R_l"),
    ({"solver": {"name": "snopt"}}, "snopt.*valid: fatrop, ipopt"),
    ({"horizon": {"matching_points": 1}}, "matching_points"),
    ({"overload": {"hold_s": 0.0}}, "overload: .*hold_s > 0"),
    ({"overload": {"speed_mps": -1.0}}, "overload: speed_mps >= 0"),
    ({"overload": {"blind_s": 0.0}}, "overload: .*blind_s > 0"),
    ({"overload": {"window_solves": 20}}, "local_planner.overload: unknown key"),
])
def test_bad_values_are_rejected(data, match):
    with pytest.raises(ConfigError, match=match):
        from_dict(LocalPlannerConfig, data, "local_planner")
