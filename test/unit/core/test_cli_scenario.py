"""The command line: verb listing and the scenario verb."""
from __future__ import annotations

import math

import pytest

from ommp_ros1.cli import main

from maphelpers import write_robots


def test_help_lists_verbs(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "scenario" in out and "bench" in out


def test_list_names_every_shipped_scenario(capsys):
    assert main(["scenario", "list"]) == 0
    out = capsys.readouterr().out
    for name in ("warehouse", "warehouse_64", "random", "queuing", "replan"):
        assert name in out


def test_show_named_scenario(tmp_path, capsys):
    png = tmp_path / "w.png"
    assert main(["scenario", "show", "warehouse", "--robots-count", "8", "--out", str(png)]) == 0
    out = capsys.readouterr().out
    assert "500 x 300 px = 25 m x 15 m at 0.05 m/px" in out and "8 robots" in out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_show_map_and_robots_files(tmp_path, room, capsys):
    robots = write_robots(tmp_path, [("a", (0.6, 0.6, 0.0), (3.4, 1.4, math.pi))])
    assert main(["scenario", "show", "--map", str(room), "--robots", str(robots),
                 "--out", str(tmp_path / "r.png")]) == 0
    assert "40 x 20 px" in capsys.readouterr().out


def test_bad_input_exits_2_with_message(tmp_path, room, capsys):
    robots = write_robots(tmp_path, [("z", (9.0, 0.6, 0.0), (3.4, 1.4, 0.0))])
    assert main(["scenario", "show", "--map", str(room), "--robots", str(robots),
                 "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "robot z: start (9.00, 0.60) is off the map" in err
    assert not (tmp_path / "x.png").exists()
    assert main(["scenario", "show", "nowhere", "--out", str(tmp_path / "y.png")]) == 2
    assert "unknown scenario 'nowhere'" in capsys.readouterr().err
