"""Strict config loading: nesting, type checks, unknown keys, validate()."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Tuple

import pytest

from ommp_ros1.config import from_dict, load_yaml, to_dict
from ommp_ros1.errors import ConfigError


@dataclass(frozen=True)
class Limits:
    wheel_speed_mps: float = 2.0
    wheel_accel_mps2: float = 1.5

    def validate(self) -> None:
        if self.wheel_speed_mps <= 0:
            raise ValueError("wheel_speed_mps must be positive")


@dataclass(frozen=True)
class Planner:
    points: int = 15
    name: str = "fatrop"
    fallback: Optional[str] = None
    gains: Tuple[float, ...] = (1.0, 2.0)
    limits: Limits = field(default_factory=Limits)


def test_defaults_and_nested_values():
    cfg = from_dict(Planner, {"points": 10, "limits": {"wheel_speed_mps": 1}, "gains": [3, 4]})
    assert cfg.points == 10 and cfg.limits.wheel_speed_mps == 1.0 and cfg.gains == (3.0, 4.0)
    assert isinstance(cfg.limits.wheel_speed_mps, float)
    assert to_dict(cfg)["limits"]["wheel_accel_mps2"] == 1.5
    assert from_dict(Planner, None) == Planner()


@pytest.mark.parametrize("data, match", [
    ({"pionts": 3}, r"planner: unknown key\(s\) pionts; valid keys: fallback, gains, limits, name, points"),
    ({"points": 2.5}, r"planner.points: expected an integer"),
    ({"points": True}, r"planner.points: expected an integer"),
    ({"limits": {"wheel_speed_mps": "fast"}}, r"planner.limits.wheel_speed_mps: expected a number"),
    ({"limits": {"wheel_speed_mps": -1}}, r"planner.limits: wheel_speed_mps must be positive"),
    ({"limits": 3}, r"planner.limits: expected a mapping"),
    ({"gains": 3}, r"planner.gains: expected a list"),
    ({"fallback": 3}, r"planner.fallback: 3 does not fit"),
])
def test_errors_name_the_key(data, match):
    with pytest.raises(ConfigError, match=match):
        from_dict(Planner, data, "planner")


def test_load_yaml_errors(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_yaml(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [")
    with pytest.raises(ConfigError, match=f"{bad}: malformed YAML"):
        load_yaml(bad)
