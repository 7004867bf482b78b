"""``python -m ommp_ros1 plan``: the JSON it writes, the PNG, and failures named per robot."""
from __future__ import annotations

import json

import numpy as np

from ommp_ros1.cli import main

from maphelpers import write_map, write_robots


def _room(tmp_path, wall: bool = False):
    """An 8 m x 4 m room at 0.1 m with a pillar (and optionally a wall cutting it in two)."""
    px = np.full((40, 80), 254, np.uint8)
    px[0, :] = px[-1, :] = px[:, 0] = px[:, -1] = 0
    px[15:25, 35:45] = 0
    if wall:
        px[:, 60:62] = 0
    return write_map(tmp_path, px)


def test_plan_writes_every_robot_path_as_json_and_draws_png(tmp_path, capsys):
    robots = write_robots(tmp_path, [("a", (0.8, 0.8, 0.0), (7.2, 3.2, 0.0)),
                                     ("b", (0.8, 3.2, 0.0), (7.2, 0.8, 1.0))])
    out, png = tmp_path / "p.json", tmp_path / "p.png"
    assert main(["plan", "--map", str(_room(tmp_path)), "--robots", str(robots), "--order", "3",
                 "--out", str(out), "--png", str(png)]) == 0
    doc = json.loads(out.read_text())
    assert doc["robot_radius"] == 0.35 and doc["map"].endswith("m.yaml") and doc["errors"] == []
    assert set(doc["timing_s"]) == {"ags", "fit", "total"}
    assert [r["id"] for r in doc["robots"]] == ["a", "b"]
    for robot in doc["robots"]:
        path = np.array(robot["path"])
        assert np.allclose(path[0], robot["start"][:2], atol=1e-4)
        assert np.allclose(path[-1], robot["goal"][:2], atol=1e-4)
        assert np.linalg.norm(np.diff(path, axis=0), axis=1).max() <= 0.05 + 1e-4
        assert robot["length_m"] > 6.4
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "2/2 robots planned" in capsys.readouterr().out


def test_unreachable_goal_exits_non_zero_naming_robot_and_cell_and_keeps_the_others(tmp_path, capsys):
    robots = write_robots(tmp_path, [("ok", (0.8, 0.8, 0.0), (5.0, 3.2, 0.0)),
                                     ("cut", (0.8, 3.2, 0.0), (7.2, 2.0, 0.0))])
    out = tmp_path / "p.json"
    assert main(["plan", "--map", str(_room(tmp_path, wall=True)), "--robots", str(robots),
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "robot cut" in err and "cell (20, 72)" in err
    doc = json.loads(out.read_text())
    assert [r["id"] for r in doc["robots"]] == ["ok"]
    assert doc["errors"][0]["id"] == "cut" and doc["errors"][0]["cell"] == [20, 72]


def test_bad_order_is_a_config_error(tmp_path, capsys):
    robots = write_robots(tmp_path, [("a", (0.8, 0.8, 0.0), (7.2, 3.2, 0.0))])
    assert main(["plan", "--map", str(_room(tmp_path)), "--robots", str(robots), "--order", "0",
                 "--out", str(tmp_path / "p.json")]) == 2
    assert "order must be >= 1" in capsys.readouterr().err


def test_start_inside_the_margin_is_planned_from_where_it_stands(tmp_path, capsys):
    """0.37 m from the wall: the disc is clear, but the cell is inside the configuration
    space's half-cell margin; the path joins it to the nearest free cell."""
    robots = write_robots(tmp_path, [("near", (0.47, 2.0, 0.0), (7.2, 2.0, 0.0))])
    out = tmp_path / "p.json"
    assert main(["plan", "--map", str(_room(tmp_path)), "--robots", str(robots), "--out", str(out)]) == 0
    path = np.array(json.loads(out.read_text())["robots"][0]["path"])
    assert np.allclose(path[0], (0.47, 2.0), atol=1e-4) and np.allclose(path[-1], (7.2, 2.0), atol=1e-4)
    assert np.linalg.norm(np.diff(path, axis=0), axis=1).max() <= 0.05 + 1e-4
