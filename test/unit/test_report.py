"""report: a fleet's bag (written here with rosbags' writer) becomes the simulator's outputs."""
from __future__ import annotations

import csv
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from ommp_ros1.cli import main as cli_main
from ommp_ros1.report import (MSG_DIR, BagError, bag_fleet, driver_robot, read_bag, solve_figures, typestore,
                              write_report)
from ommp_ros1.sim.output import HEADER, ROBOT_KEYS, SUMMARY_KEYS

rosbag1 = pytest.importorskip("rosbags.rosbag1")
STORE = typestore()
T = STORE.types
# LocalTrajectory as recorded before it carried the solve figures (commit 318c230)
OLD_TRAJECTORY = """std_msgs/Header header
string robot_id
float64 weight
float64 radius
ommp_ros1/TrajectoryPoint[] points
"""
PERIOD_S = 0.05


def old_store():
    """A typestore with the old LocalTrajectory (and today's other messages)."""
    with tempfile.TemporaryDirectory() as tmp:
        for path in MSG_DIR.glob("*.msg"):
            (Path(tmp) / path.name).write_text(path.read_text())
        (Path(tmp) / "LocalTrajectory.msg").write_text(OLD_TRAJECTORY)
        return typestore(Path(tmp))


OLD_STORE = old_store()
OLD_T = OLD_STORE.types


def _header(t: float, frame: str = "map"):
    stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(round((t % 1) * 1e9)))
    return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)


def _pose(x: float, y: float, yaw: float = 0.0):
    geo = "geometry_msgs/msg/"
    return T[geo + "Pose"](position=T[geo + "Point"](x=x, y=y, z=0.0),
                           orientation=T[geo + "Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                             w=math.cos(yaw / 2)))


def _grid(t: float):
    """A 10 m x 4 m free room at 0.1 m with a wall on its border."""
    data = np.zeros((40, 100), np.int8)
    data[0, :] = data[-1, :] = 100
    data[:, 0] = data[:, -1] = 100
    info = T["nav_msgs/msg/MapMetaData"](map_load_time=_header(t).stamp, resolution=0.1, width=100,
                                         height=40, origin=_pose(0.0, 0.0))
    return T["nav_msgs/msg/OccupancyGrid"](header=_header(t), info=info, data=data.ravel())


def _state(t, rid, x, y, vr, vl, status, yaw=0.0):
    pose = T["geometry_msgs/msg/Pose2D"](x=x, y=y, theta=yaw)
    return T["ommp_ros1/msg/RobotState"](header=_header(t), robot_id=rid, pose=pose, v_right=vr,
                                         v_left=vl, weight=0.0, replan=False, status=status, message="")


def _path(t, rid, xy, revision, replanned):
    poses = [T["geometry_msgs/msg/PoseStamped"](header=_header(t), pose=_pose(x, y)) for x, y in xy]
    path = T["nav_msgs/msg/Path"](header=_header(t), poses=poses)
    return T["ommp_ros1/msg/WeightedPath"](header=_header(t), robot_id=rid, revision=revision,
                                           replanned=replanned, path=path,
                                           weight=np.zeros(len(xy)), curvature=np.zeros(len(xy)))


def _trajectory(t, rid, radius, solve=None):
    """``solve``: (status, NLP wall [s], cycle [s], missed periods); None: the old message."""
    if solve is None:
        return OLD_T["ommp_ros1/msg/LocalTrajectory"](header=_header(t), robot_id=rid, weight=0.0,
                                                      radius=radius, points=[])
    status, wall, cycle, missed = solve
    return T["ommp_ros1/msg/LocalTrajectory"](
        header=_header(t), robot_id=rid, weight=0.0, radius=radius, points=[], status=status,
        solver="fatrop", solver_status="1", solve_time=wall, cpu_time=0.5 * wall, cycle_time=cycle,
        missed_periods=missed, period=PERIOD_S)


def solve_plan(rid: str, k: int):
    """Solve k (of 60, 20 Hz) of a robot: r0 always solves, 2-8 ms, late at k = 10 and 20, one missed
    period before k = 30; r1 takes 4 ms, falls back at k = 5 and brakes at k = 6."""
    if rid == "r0":
        wall = 0.002 + 0.0001 * k
        return 0, wall, (0.06 if k in (10, 20) else wall + 0.001), int(k == 30)
    return {5: 1, 6: 2}.get(k, 0), 0.004, 0.005, 0


def _diagnostics(t, name, rate):
    dm = "diagnostic_msgs/msg/"
    values = [T[dm + "KeyValue"](key="rate_0x111_hz", value=f"{rate:.1f}"),
              T[dm + "KeyValue"](key="state", value="running")]
    status = T[dm + "DiagnosticStatus"](level=b"\x00"[0], name=name, message="", hardware_id="",
                                        values=values)
    return T[dm + "DiagnosticArray"](header=_header(t), status=[status])


def write_bag(path: Path, ns: str = "/fa/", gap_m: float = 1.0, state_offset_m: float = 0.0,
              with_map: bool = True, t_start: float = 100.0, solves: bool = True,
              driver_names=("r0 base_driver", "elsewhere base_driver")) -> Path:
    """Two robots driving towards each other along y = 2 at 1 m/s from t_start + 1 s; they stop
    ``gap_m`` apart, r0 reports ARRIVED at t_start + 4 s, r1 never does; r1 replans once.
    ``state_offset_m`` shifts the state poses off the true poses (odometry drift). With
    ``solves`` both publish local trajectories at 20 Hz from t_start + 1.01 s (see solve_plan),
    else r1 publishes one in the old message. ``driver_names``: r0's driver status, another's."""
    writer = rosbag1.Writer(path)
    writer.open()
    conns = {}

    def put(topic, msg, t):
        store = STORE if msg.__class__ is T.get(msg.__msgtype__) else OLD_STORE
        if topic not in conns:
            conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=store)
        writer.write(conns[topic], int(round(t * 1e9)), store.serialize_ros1(msg, msg.__msgtype__))

    if with_map:
        put(ns + "map", _grid(t_start), t_start)
    for k, rate in enumerate((0.0, 199.0, 200.0, 201.0)):  # r0's driver; the first before it ran
        put("/diagnostics", _diagnostics(t_start + k, driver_names[0], rate), t_start + k)
    put("/diagnostics", _diagnostics(t_start, driver_names[1], 5.0), t_start)
    stop = 0.5 * (6.0 - gap_m)  # each robot's travel [m]: 2 -> 2+stop and 8 -> 8-stop
    put(ns + "r0/weighted_path", _path(t_start + 1.0, "r0", [(2.0, 2.0), (2.0 + stop, 2.0)], 1, False),
        t_start + 1.0)
    put(ns + "r1/weighted_path", _path(t_start + 1.0, "r1", [(8.0, 2.0), (5.0, 2.0), (8.0 - stop, 2.0)], 1,
                                       False), t_start + 1.0)
    put(ns + "r1/weighted_path", _path(t_start + 2.0, "r1", [(7.0, 2.0), (8.0 - stop, 2.0)], 2, True),
        t_start + 2.0)
    if not solves:
        put(ns + "r1/local_trajectory", _trajectory(t_start + 1.0, "r1", 0.4), t_start + 1.0)
    for k in range(60 if solves else 0):
        t = t_start + 1.01 + k * PERIOD_S
        for rid in ("r0", "r1"):
            put(ns + rid + "/local_trajectory", _trajectory(t, rid, 0.4, solve_plan(rid, k)), t + 0.005)
    for k in range(0, 601):  # 0 .. 6 s at 100 Hz
        t = t_start + k * 0.01
        travel = min(max(t - t_start - 1.0, 0.0), stop)
        moving = 0.0 < t - t_start - 1.0 < stop
        x0, x1 = 2.0 + travel, 8.0 - travel
        for rid, x, yaw in (("r0", x0, 0.0), ("r1", x1, math.pi)):
            pose = T["geometry_msgs/msg/PoseStamped"](header=_header(t), pose=_pose(x, 2.0, yaw))
            put(ns + rid + "/true_pose", pose, t)
        if k % 10 == 0:
            v = 1.0 if moving else 0.0
            status0 = 3 if t >= t_start + 4.0 else 1
            put(ns + "r0/state", _state(t, "r0", x0 + state_offset_m, 2.0, v, v, status0), t)
            put(ns + "r1/state", _state(t, "r1", x1 + state_offset_m, 2.0, v, v, 1, math.pi), t)
    writer.close()
    return path


@pytest.fixture
def bag(tmp_path):
    return write_bag(tmp_path / "run.bag", state_offset_m=0.5)


def _rows(path: Path):
    with open(path, newline="", encoding="utf-8") as stream:
        return list(csv.reader(stream))


def test_trajectories_follow_the_true_poses_at_common_instants(bag, tmp_path):
    write_report(bag, tmp_path / "out", plots=False)
    rows = _rows(tmp_path / "out" / "trajectories.csv")
    assert tuple(rows[0]) == HEADER
    body = rows[1:]
    times = sorted({float(r[0]) for r in body})
    assert times[0] == 0.0 and np.allclose(np.diff(times), 0.05, atol=1e-3)  # time 0 = first path
    assert len(body) == 2 * len(times)  # every robot at every instant
    by = {(float(r[0]), r[1]): r for r in body}
    # true_pose wins over the state's drifted pose: r0 at t = 1 s has driven 1 m from x = 2
    assert float(by[(1.0, "r0")][2]) == pytest.approx(3.0, abs=0.02)
    assert float(by[(1.0, "r1")][2]) == pytest.approx(7.0, abs=0.02)
    assert abs(float(by[(1.0, "r1")][4])) == pytest.approx(math.pi, abs=1e-3)
    assert float(by[(1.0, "r0")][5]) == pytest.approx(1.0)  # v_left from the state


def test_summary_has_the_simulators_keys_and_the_runs_figures(bag, tmp_path):
    write_report(bag, tmp_path / "out", plots=False)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert tuple(summary) == SUMMARY_KEYS
    assert [tuple(r) for r in summary["robots"]] == [ROBOT_KEYS, ROBOT_KEYS]
    r0, r1 = summary["robots"]
    assert (r0["id"], r0["reached"], r0["arrival_s"]) == ("r0", True, pytest.approx(3.0))
    assert (r1["reached"], r1["arrival_s"]) == (False, None)
    assert summary["makespan_s"] is None and summary["sum_of_arrival_s"] is None
    assert r0["path_length_m"] == pytest.approx(2.5) and r1["path_length_m"] == pytest.approx(3.5)  # 8 -> 5 -> 5.5
    assert (r0["replans"], r1["replans"]) == (0, 1)
    assert r0["start"][:2] == pytest.approx([2.0, 2.0]) and r1["goal"][:2] == pytest.approx([5.5, 2.0])
    assert summary["robot_radius"] == pytest.approx(0.4)  # from the local trajectory
    assert summary["min_separation_m"] == pytest.approx(1.0, abs=0.01)
    assert summary["collisions"] == 0
    walls = [solve_plan(rid, k)[1] for rid in ("r0", "r1") for k in range(60)]
    assert summary["solve_ms"] == {"median": pytest.approx(np.median(walls) * 1e3, abs=1e-3),
                                   "p95": pytest.approx(np.percentile(walls, 95) * 1e3, abs=1e-3),
                                   "max": pytest.approx(7.9, abs=1e-3)}
    assert summary["fallbacks"] == 2  # r1's fallback and braking plans
    assert summary["wall_s"] == pytest.approx(6.0, abs=0.01)
    assert summary["map"].endswith("run.bag:/fa/map")
    rates = json.loads((tmp_path / "out" / "bus_rates.json").read_text())
    assert rates == {"r0": {"rate_0x111_hz": pytest.approx(199.5)}}  # median; other fleets ignored


def test_solves_json_has_the_period_figures_fleet_wide_and_per_robot(bag, tmp_path):
    summary = write_report(bag, tmp_path / "out", plots=False)
    solves = json.loads((tmp_path / "out" / "solves.json").read_text())
    assert solves == summary["solves"]
    assert solves["period_ms"] == pytest.approx(50.0)
    # 120 solves, 2 published after their period, 1 period without a solve
    assert (solves["solves"], solves["late"], solves["missed_periods"]) == (120, 2, 1)
    assert solves["within_period"] == pytest.approx(118 / 121, abs=1e-5)
    assert solves["statuses"] == {"solved": 118, "fallback": 1, "braking": 1, "evading": 0}
    r0, r1 = solves["robots"]["r0"], solves["robots"]["r1"]
    assert (r0["fallbacks"], r1["fallbacks"]) == (0, 2)
    assert r0["within_period"] == pytest.approx(58 / 61, abs=1e-5) and r1["within_period"] == 1.0
    assert r0["cycle_ms"]["max"] == pytest.approx(60.0) and r1["cpu_ms"]["median"] == pytest.approx(2.0)
    assert solves["solve_ms"] == summary["solve_ms"]


def test_solve_figures_keep_a_time_window(bag):
    data = read_bag(bag)
    first = solve_figures(data, 101.0, 101.0 + 9.5 * PERIOD_S)  # solves 0 .. 9 of each robot
    assert (first["solves"], first["late"], first["fallbacks"]) == (20, 0, 2)
    assert first["within_period"] == 1.0
    assert solve_figures(data, 200.0, 300.0) is None  # no solve in it
    # r0's solve 30 (102.51 s) follows a period without a solve: in the window only if it began in it
    assert solve_figures(data, 102.5, 110.0)["missed_periods"] == 0
    assert solve_figures(data, 102.44, 110.0)["missed_periods"] == 1


def test_a_bag_from_before_the_solve_figures_still_reads(tmp_path):
    bag = write_bag(tmp_path / "old.bag", solves=False)
    summary = write_report(bag, tmp_path / "out", plots=False)
    assert summary["solve_ms"] == {"median": None, "p95": None, "max": None}
    assert summary["fallbacks"] is None and summary["solves"] is None
    assert json.loads((tmp_path / "out" / "solves.json").read_text()) is None
    assert summary["robot_radius"] == pytest.approx(0.4)  # the old local trajectory was decoded


def test_driver_statuses_are_told_apart_by_namespace(tmp_path):
    assert driver_robot("/fa/r0/base_driver", "/fa/") == "r0"
    assert driver_robot("/r0/base_driver", "/") == "r0"
    assert driver_robot("/fb/r0/base_driver", "/fa/") == ""  # another fleet's r0
    assert driver_robot("/fa/r0/base_driver", "/") == ""
    assert driver_robot("r0 base_driver", "/fa/") == "r0"  # bags from before the namespaced name
    assert driver_robot("fleet_spawner: /fa/r0", "/fa/") == ""
    bag = write_bag(tmp_path / "ns.bag", driver_names=("/fa/r0/base_driver", "/fb/r0/base_driver"))
    write_report(bag, tmp_path / "out", plots=False)
    rates = json.loads((tmp_path / "out" / "bus_rates.json").read_text())
    assert rates == {"r0": {"rate_0x111_hz": pytest.approx(199.5)}}  # /fb/'s r0 (5 Hz) left out


def test_robots_closer_than_two_radii_are_a_collision(tmp_path):
    bag = write_bag(tmp_path / "crash.bag", gap_m=0.5)
    summary = write_report(bag, tmp_path / "out", plots=False)
    assert summary["collisions"] == 1
    assert summary["min_separation_m"] == pytest.approx(0.5, abs=0.01)


def test_a_robot_stuck_at_the_end_is_a_deadlock(tmp_path):
    bag = write_bag(tmp_path / "long.bag")
    data = read_bag(bag)
    data.end_s += 20.0  # the same bag, 20 s longer with nobody moving
    from ommp_ros1.report import build_run
    run = build_run(data)
    assert run.deadlock == {"t": pytest.approx(25.0, abs=0.06), "robots": ["r1"]}


def test_plots_and_cli(bag, tmp_path, capsys):
    status = cli_main(["report", str(bag), "--out", str(tmp_path / "cli")])
    assert status == 0
    printed = capsys.readouterr().out
    assert "1/2 robots arrived" in printed
    assert "0x111 command stream (median per driver): 199.5 to 199.5 Hz" in printed
    for name in ("trajectories.png", "speeds.png", "separation.png", "solve_times.png", "animation.gif"):
        assert (tmp_path / "cli" / name).stat().st_size > 1000


def test_fleet_namespace_is_found_and_can_be_chosen(tmp_path):
    assert bag_fleet(write_bag(tmp_path / "a.bag")) == ("/fa/", ["r0", "r1"])
    assert bag_fleet(write_bag(tmp_path / "b.bag", ns="/")) == ("/", ["r0", "r1"])
    assert bag_fleet(tmp_path / "a.bag", ns="fa") == ("/fa/", ["r0", "r1"])


def test_bad_bags_are_named(tmp_path):
    with pytest.raises(BagError, match="missing.bag: no such bag file"):
        write_report(tmp_path / "missing.bag", tmp_path / "out")
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag at all")
    with pytest.raises(BagError, match="junk.bag: not a readable ROS 1 bag"):
        write_report(junk, tmp_path / "out")
    bag = write_bag(tmp_path / "fa.bag")
    with pytest.raises(BagError, match="no fleet in namespace /fb/; the bag has /fa/"):
        write_report(bag, tmp_path / "out", ns="/fb")
    nomap = write_bag(tmp_path / "nomap.bag", with_map=False)
    with pytest.raises(BagError, match="no /fa/map in the bag; name the scenario"):
        write_report(nomap, tmp_path / "out")
    assert cli_main(["report", str(tmp_path / "missing.bag"), "--out", str(tmp_path / "o")]) == 2


def test_a_bag_without_a_fleet_is_an_error(tmp_path):
    path = tmp_path / "empty.bag"
    writer = rosbag1.Writer(path)
    writer.open()
    conn = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=STORE)
    writer.write(conn, 1, STORE.serialize_ros1(T["std_msgs/msg/String"](data="hi"), "std_msgs/msg/String"))
    writer.close()
    with pytest.raises(BagError, match="no ommp_ros1/RobotState topics"):
        bag_fleet(path)


def test_two_fleets_need_a_choice(tmp_path):
    path = tmp_path / "two.bag"
    writer = rosbag1.Writer(path)
    writer.open()
    for ns in ("/fa/", "/fb/"):
        conn = writer.add_connection(ns + "r0/state", "ommp_ros1/msg/RobotState", typestore=STORE)
        writer.write(conn, 1, STORE.serialize_ros1(_state(0.0, "r0", 1.0, 1.0, 0.0, 0.0, 0),
                                                   "ommp_ros1/msg/RobotState"))
    writer.close()
    with pytest.raises(BagError, match=r"several fleets \(/fa/, /fb/\); choose one with --ns"):
        bag_fleet(path)
    assert bag_fleet(path, ns="/fb/") == ("/fb/", ["r0"])


def test_a_late_answer_driven_a_period_later_is_not_an_on_time_solve():
    """The local planner drives a re-checked late answer (solved, no solve time) in the period after
    it: that period ran no solve, so it must not raise the share of solves within their period."""
    from ommp_ros1.report import _solve_block
    # columns: stamp, status, solve time, cpu, cycle time, missed periods, period
    rows = np.array([[0.00, 0, 0.004, 0.003, 0.010, 0, PERIOD_S],
                     [0.05, 1, 0.300, 0.030, 0.320, 0, PERIOD_S],   # late: the fallback was driven
                     [0.37, 0, 0.000, 0.000, 0.002, 0, PERIOD_S],   # its answer, re-checked and driven
                     [0.42, 0, 0.004, 0.003, 0.010, 0, PERIOD_S]])
    block = _solve_block(rows)
    assert (block["solves"], block["late"], block["reused_late"]) == (4, 1, 1)
    assert block["within_period"] == pytest.approx(2 / 4)


def test_overdue_forecasts_are_counted_apart_from_the_solves():
    """While a solve is overdue the node publishes the slowed plan (OVERDUE) at 10 Hz: not a solve,
    so it must neither raise nor lower the share of solves within their period."""
    from ommp_ros1.report import BagData, RobotTrack, _take, solve_figures
    track = RobotTrack("r0")
    _take(track, "local_trajectory", 0.0, _trajectory(0.0, "r0", 0.3, (0, 0.004, 0.005, 0)))
    _take(track, "local_trajectory", 0.2, _trajectory(0.2, "r0", 0.3, (4, 0.0, 0.0, 0)))
    _take(track, "local_trajectory", 0.3, _trajectory(0.3, "r0", 0.3, (1, 0.3, 0.31, 5)))
    figures = solve_figures(BagData("x.bag", "/", [track], None, 0.0, 1.0))
    assert (figures["solves"], figures["overdue_forecasts"], figures["late"]) == (2, 1, 1)
    assert figures["within_period"] == pytest.approx(1 / 7, abs=1e-5)
