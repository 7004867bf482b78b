"""bench ros_fleet: the figures of one recorded fleet run, from its bag alone (no ROS)."""
from __future__ import annotations

import pytest

from ommp_ros1.bench.ros_fleet import BenchError, descendants, measure, slipped
from ommp_ros1.report import read_bag

pytest.importorskip("rosbags.rosbag1")
from test_report import write_bag  # noqa: E402  (the report tests' two-robot bag)


def test_the_window_starts_at_the_last_robots_first_solved_plan(tmp_path):
    # both robots solve from 101.01 s at 20 Hz; a 1.98 s window holds solves 0 .. 39 of each
    fig = measure(read_bag(write_bag(tmp_path / "run.bag")), 1.98)
    assert fig["window_s"] == pytest.approx(1.98)
    s = fig["solves"]
    # r0's two late solves and its missed period, r1's fallback and braking plans are in it
    assert (s["solves"], s["late"], s["missed_periods"], s["fallbacks"]) == (80, 2, 1, 2)
    assert s["within_period"] == pytest.approx(78 / 81, abs=1e-5)
    assert fig["en_route_within"] == pytest.approx(78 / 81, abs=1e-5)  # r0 arrives at 104 s
    assert fig["arrived"] == 0
    # r0's driver reported 200 Hz at 102 s in the window (199 Hz at 101 s and 201 Hz at 103 s are not)
    assert fig["rate_0x111"] == {"buses": 1, "mean_min_hz": 200.0, "mean_max_hz": 200.0,
                                 "window_min_hz": 200.0, "window_max_hz": 200.0}


def test_a_robot_that_never_solved_leaves_no_window(tmp_path):
    data = read_bag(write_bag(tmp_path / "run.bag"))
    data.robots[1].solves = [r for r in data.robots[1].solves if r[1] != 0]  # r1: only its two fallbacks
    with pytest.raises(BenchError, match="run.bag: not every robot published a solved local trajectory"):
        measure(data, 2.0)


def test_solves_after_arrival_are_left_out_en_route(tmp_path):
    fig = measure(read_bag(write_bag(tmp_path / "run.bag")), 10.0)  # to the end of the bag (106 s)
    assert fig["arrived"] == 1 and fig["window_s"] == pytest.approx(4.99)
    assert fig["solves"]["solves"] == 120 and fig["en_route_within"] == pytest.approx(118 / 121, abs=1e-5)


def test_a_run_is_judged_by_the_share_and_the_bus_rates():
    def fig(share, low, high, failures=()):
        return {"solves": {"within_period": share}, "robot_failures": list(failures),
                "rate_0x111": {"mean_min_hz": low, "mean_max_hz": high}}

    assert slipped(fig(0.995, 198.5, 201.5)) == []
    assert slipped(fig(0.985, 199.0, 200.0)) == ["98.5 % of solves within their period"]
    assert slipped(fig(1.0, 197.0, 200.0)) == ["0x111 bus means 197.0-200.0 Hz"]
    assert slipped(fig(1.0, 199.0, 202.5)) == ["0x111 bus means 199.0-202.5 Hz"]
    assert slipped(fig(1.0, None, None)) == ["0x111 bus means None-None Hz"]
    assert slipped(fig(1.0, 200.0, 200.0, ["fleet_spawner: robot r2 did not come up"])) == [
        "fleet_spawner: robot r2 did not come up"]


def test_a_bag_without_solve_figures_is_named(tmp_path):
    bag = write_bag(tmp_path / "old.bag", solves=False)
    with pytest.raises(BenchError, match="old.bag: not every robot published a solved local trajectory"):
        measure(read_bag(bag), 2.0)


def test_the_fleets_processes_are_its_launchs_process_tree():
    # pid: (parent, CPU): roslaunch 10 started 11 (the spawner, which started 12) and 13; 20 is someone else's
    table = {1: (0, 5), 10: (1, 1), 11: (10, 2), 12: (11, 3), 13: (10, 1), 20: (1, 4)}
    assert sorted(descendants(10, table)) == [10, 11, 12, 13]
    assert descendants(99, table) == [99]
