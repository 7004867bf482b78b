"""MovingAI .map/.scen reading, on the shipped benchmark copies and on broken files."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ommp_ros1.errors import MapError, ScenarioError
from ommp_ros1.movingai import load_movingai_map, load_movingai_scen
from ommp_ros1.scenario import load_movingai

BENCH = Path(__file__).resolve().parents[4] / "shared" / "benchmarks" / "movingai"
WAREHOUSE = BENCH / "maps" / "warehouse-10-20-10-2-1.map"
needs_bench = pytest.mark.skipif(not WAREHOUSE.exists(), reason="shared MovingAI copies not present")


def write(tmp_path, text, name="t.map"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_small_map_geometry(tmp_path):
    path = write(tmp_path, "type octile\nheight 2\nwidth 3\nmap\n.@.\n..T\n")
    grid = load_movingai_map(path, cell=0.5)
    assert grid.resolution == pytest.approx(0.1) and grid.data.shape == (10, 15)
    # top-left '.' stays free; '@' (row 0, col 1) is at the top: grid rows 5..9
    assert not grid.blocked[9, 0] and grid.blocked[9, 5] and grid.blocked[0, 10]
    assert np.count_nonzero(grid.blocked) == 2 * 25


def test_scen_poses_and_errors(tmp_path):
    good = "version 1\n0\tt.map\t3\t2\t0\t0\t2\t1\t2.4\n"
    agents = load_movingai_scen(write(tmp_path, good, "t.scen"), (3, 2), cell=1.0)
    (aid, start, goal), = agents
    assert aid == "a0" and (start.x, start.y) == (0.5, 1.5) and (goal.x, goal.y) == (2.5, 0.5)
    with pytest.raises(ScenarioError, match=r"t.scen:2: scenario is for a 4x2 map"):
        load_movingai_scen(write(tmp_path, good.replace("\t3\t2\t", "\t4\t2\t"), "t.scen"), (3, 2))
    with pytest.raises(ScenarioError, match=r":2: expected 9 tab-separated fields"):
        load_movingai_scen(write(tmp_path, "version 1\n0 t.map 3 2\n", "t.scen"), (3, 2))
    with pytest.raises(ScenarioError, match=r":2: goal cell \(5, 1\) is off"):
        load_movingai_scen(write(tmp_path, good.replace("\t2\t1\t2.4", "\t5\t1\t2.4"), "t.scen"), (3, 2))


@pytest.mark.parametrize("text, match", [
    ("type octile\nheight 2\nwidth 3\nmap\n...\n", "expected 2 rows, found 1"),
    ("type octile\nheight 1\nwidth 3\nmap\n....\n", r":5: expected 3 characters"),
    ("height 1\nwidth 3\n...\n", "expected the header"),
])
def test_bad_maps(tmp_path, text, match):
    with pytest.raises(MapError, match=match):
        load_movingai_map(write(tmp_path, text))


@needs_bench
def test_benchmark_warehouse_scenario():
    scen = BENCH / "scen" / "warehouse-10-20-10-2-1-random-1.scen"
    scenario = load_movingai(WAREHOUSE, scen, cell=1.0, robots_count=100)
    assert len(scenario.robots) == 100
    assert scenario.map.size_m == pytest.approx((161.0, 63.0))
    free_cells = np.count_nonzero(~scenario.map.blocked) / 100  # 10 x 10 px per cell
    assert free_cells == 5699
