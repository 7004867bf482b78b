"""trajectories.csv and summary.json: format, streaming, key set, failure paths."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from ommp_ros1.sim.output import HEADER, SUMMARY_KEYS, OutputError, TrajectoryWriter, prepare, write_summary


def test_rows_are_streamed_with_the_issue_header(tmp_path):
    writer = TrajectoryWriter(tmp_path / "trajectories.csv", ["a", "b"])
    states = np.array([[1.0, 2.0, 0.5, 0.25, 7.0], [3.0, 4.0, 0.0, 0.0, -0.1]])  # [x, y, v_r, v_l, theta]
    writer.write(0.0, states)
    rows = list(csv.reader(open(tmp_path / "trajectories.csv")))  # readable before close: flushed
    assert tuple(rows[0]) == HEADER == ("t", "robot", "x", "y", "theta", "v_left", "v_right")
    t, robot, x, y, theta, v_left, v_right = rows[1]
    assert (robot, float(x), float(y), float(v_left), float(v_right)) == ("a", 1.0, 2.0, 0.25, 0.5)
    assert float(theta) == pytest.approx(7.0 - 2 * math.pi, abs=1e-4)  # wrapped to (-pi, pi]
    writer.close()
    times, kept = writer.arrays()
    assert times.tolist() == [0.0] and kept.shape == (1, 2, 5)


def test_summary_has_exactly_the_keys(tmp_path):
    doc = {k: None for k in SUMMARY_KEYS}
    doc.update(min_separation_m=float("inf"), collisions=np.int64(2), wall_s=np.float64(1.5))
    write_summary(tmp_path / "summary.json", doc)
    back = json.loads((tmp_path / "summary.json").read_text())
    assert list(back) == list(SUMMARY_KEYS)
    assert back["min_separation_m"] is None and back["collisions"] == 2 and back["wall_s"] == 1.5
    with pytest.raises(ValueError, match="missing.*scenario"):
        write_summary(tmp_path / "s.json", {k: None for k in SUMMARY_KEYS[1:]})


def test_output_folder_errors_name_the_path(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match="file"):
        prepare(blocker / "sub")
    with pytest.raises(OutputError, match="is not a folder|cannot create"):
        prepare(blocker)


def test_shipped_sim_yaml_equals_the_defaults():
    from pathlib import Path

    from ommp_ros1.config import from_dict, load_yaml
    from ommp_ros1.sim.config import SimConfig

    path = Path(__file__).resolve().parents[3] / "config" / "sim.yaml"
    assert from_dict(SimConfig, load_yaml(path), "sim") == SimConfig()


def test_bad_sim_config_names_the_key():
    from ommp_ros1.config import from_dict
    from ommp_ros1.errors import ConfigError
    from ommp_ros1.sim.config import SimConfig

    with pytest.raises(ConfigError, match="sim: unknown key.*speed"):
        from_dict(SimConfig, {"speed": 1}, "sim")
    with pytest.raises(ConfigError, match="priority must be one of remaining, id"):
        from_dict(SimConfig, {"priority": "fifo"}, "sim")
