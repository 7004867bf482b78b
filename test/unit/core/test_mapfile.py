"""map_server loading: thresholds, negate, trinary/scale semantics, origin, bad files."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.errors import MapError
from ommp_ros1.mapfile import classify, load_map, save_map

from maphelpers import write_map


def test_trinary_thresholds_and_row_order(tmp_path):
    px = np.array([[0, 100, 254], [205, 160, 254]], np.uint8)  # top row first
    grid = load_map(write_map(tmp_path, px))
    # Row 0 of the grid is the image's bottom row.
    np.testing.assert_array_equal(grid.data, [[-1, -1, 0], [100, -1, 0]])
    assert grid.blocked.tolist() == [[True, True, False], [True, True, False]]


def test_negate_swaps_meaning(tmp_path):
    px = np.array([[0, 254]], np.uint8)
    grid = load_map(write_map(tmp_path, px, negate=1))
    assert grid.data.tolist() == [[0, 100]]


def test_scale_mode_gives_intermediate_values(tmp_path):
    px = np.array([[150, 0, 254]], np.uint8)
    grid = load_map(write_map(tmp_path, px, mode="scale"))
    assert 1 <= grid.data[0, 0] <= 99 and grid.data[0, 1] == 100 and grid.data[0, 2] == 0


def test_colour_and_alpha_are_averaged_in_trinary_mode():
    rgba = np.zeros((1, 2, 4), np.uint8)
    rgba[0, 0] = (254, 254, 254, 255)
    rgba[0, 1] = (254, 254, 254, 0)  # transparent: the average drops to 190 -> unknown band
    assert classify(rgba, False, 0.65, 0.196).tolist() == [[0, -1]]


def test_origin_and_resolution_are_honoured(tmp_path):
    px = np.full((10, 20), 254, np.uint8)
    grid = load_map(write_map(tmp_path, px, resolution=0.25, origin=[-2.0, 1.0, 0.0]))
    assert grid.size_m == (5.0, 2.5)
    x, y = grid.cell_to_world(0, 0)
    assert (x, y) == pytest.approx((-1.875, 1.125))
    assert tuple(int(v) for v in grid.world_to_cell(-1.9, 1.1)) == (0, 0)


def test_save_then_load_round_trip(tmp_path, room):
    grid = load_map(room)
    save_map(grid, tmp_path / "copy.yaml")
    again = load_map(tmp_path / "copy.yaml")
    np.testing.assert_array_equal(again.data, grid.data)
    assert again.resolution == grid.resolution


@pytest.mark.parametrize("meta, match", [
    ({"resolution": 0}, "resolution must be positive"),
    ({"resolution": -0.05}, "resolution must be positive"),
    ({"resolution": "fine"}, "resolution must be a finite number"),
    ({"origin": [0, 0]}, r"origin must be \[x, y, yaw\]"),
    ({"mode": "raw"}, "mode 'raw' is not supported"),
    ({"free_thresh": 0.9}, "free_thresh <= occupied_thresh"),
])
def test_bad_yaml_values_name_the_file(tmp_path, meta, match):
    path = write_map(tmp_path, np.full((2, 2), 254, np.uint8), **meta)
    with pytest.raises(MapError, match=match) as info:
        load_map(path)
    assert str(path) in str(info.value)


def test_missing_image_names_it(tmp_path):
    path = write_map(tmp_path, np.full((2, 2), 254, np.uint8), image="nowhere.png")
    with pytest.raises(MapError, match="nowhere.png.*no such file"):
        load_map(path)


def test_corrupt_image_is_an_error(tmp_path):
    path = write_map(tmp_path, np.full((2, 2), 254, np.uint8))
    (tmp_path / "m.png").write_bytes(b"\x89PNG garbage")
    with pytest.raises(MapError, match="not an image OpenCV can read"):
        load_map(path)


def test_malformed_yaml_and_missing_keys(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: [unclosed\n")
    with pytest.raises(MapError, match="malformed YAML"):
        load_map(bad)
    bad.write_text("resolution: 0.05\n")
    with pytest.raises(MapError, match="missing key"):
        load_map(bad)
    with pytest.raises(MapError, match="cannot read"):
        load_map(tmp_path / "absent.yaml")
