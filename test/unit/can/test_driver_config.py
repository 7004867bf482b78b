"""Driver / fake-base configuration: YAML files equal the built-in defaults, bad values named."""
from __future__ import annotations

from pathlib import Path

import pytest

from ommp_ros1.can.config import (BASE_MODELS, DriverConfig, FakeBaseConfig, load_base_models,
                                  resolve_model)
from ommp_ros1.config import from_dict, load_yaml
from ommp_ros1.errors import ConfigError

CONFIG = Path(__file__).resolve().parents[3] / "config"


def test_base_models_yaml_equals_the_built_in_table():
    assert load_base_models(CONFIG / "base_models.yaml") == BASE_MODELS


def test_driver_and_fake_base_yaml_hold_the_defaults():
    assert from_dict(DriverConfig, load_yaml(CONFIG / "driver.yaml")) == DriverConfig()
    assert from_dict(FakeBaseConfig, load_yaml(CONFIG / "fake_base.yaml")) == FakeBaseConfig()


def test_overrides_tighten_the_model_limits():
    base = from_dict(DriverConfig, {"model": "scout_2", "max_linear_mps": 1.0, "track_m": 0.6}).base()
    assert (base.max_linear_mps, base.max_angular_radps, base.track_m) == (1.0, 0.5235, 0.6)


@pytest.mark.parametrize("data, match", [
    ({"model": "bunker"}, "unknown base model 'bunker'; valid: omm_paper, scout_2, scout_mini, tracer"),
    ({"odometry_source": "gps"}, "odometry_source"),
    ({"cmd_timeout_s": 0.0}, "cmd_timeout_s must be a positive number"),
    ({"track_m": -0.4}, "track_m"),
    ({"phase_lag_s": 0.004}, "phase_lag_s"),
    ({"cmd_timeout": 0.1}, "unknown key"),
    ({"tx_realtime_priority": 100}, "tx_realtime_priority must be an integer 0-99"),
])
def test_bad_driver_config_is_rejected_by_name(data, match):
    with pytest.raises(ConfigError, match=match):
        from_dict(DriverConfig, data, "driver")


def test_bad_model_file_names_the_file_and_model(tmp_path):
    path = tmp_path / "models.yaml"
    path.write_text("mine:\n  max_linear_mps: -1\n  max_angular_radps: 1\n  max_linear_accel_mps2: 1\n"
                    "  max_angular_accel_radps2: 1\n  track_m: 0.5\n  wheel_radius_m: 0.1\n  gear_ratio: 1\n")
    with pytest.raises(ConfigError, match=r"models.yaml:mine.*max_linear_mps must be a positive"):
        load_base_models(path)
    with pytest.raises(ConfigError, match="unknown base model 'x'"):
        resolve_model("x")
