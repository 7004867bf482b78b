"""Reports of recorded runs: a fleet's rosbag turned into the simulator's outputs.

A lab-robot run and a simulated run are analysed alike: this module reads a
ROS 1 bag with ``rosbags`` (pure Python, no ROS installation needed), after
registering the package's own message definitions from ``msg/``, and writes the
same ``trajectories.csv``, ``summary.json`` and plots as ``python -m ommp_ros1
sim``, with the simulator's own writers (``sim.output``, ``sim.metrics``,
``sim.plots``).

What is read, per robot ``<ns><id>/`` of one fleet namespace ``<ns>``:
``true_pose`` (the fake bases' ground truth; when absent, the pose in
``state``), ``state`` (wheel speeds, status ARRIVED, weight), ``weighted_path``
(planned length, replans taken) and ``local_trajectory`` (the robot radius);
``<ns>map`` gives the map when no scenario is named. Time 0 is the first
``weighted_path`` of the fleet (when paths exist), as in the simulator.
``local_trajectory`` also carries each solve's figures (status, NLP wall and CPU
time, the period and whether the plan was published within it): summary.json's
``solve_ms`` (NLP wall time, as in the simulator) and ``fallbacks`` (plans not
solved) come from them, and ``solves.json`` has the period figures, fleet-wide and
per robot (:func:`solve_figures`). A bag recorded before those fields existed is
read with its own message definitions; its ``solve_ms`` is all null and
``fallbacks`` null. The base drivers' ``/diagnostics`` frame rates (e.g. the
0x111 command stream) go to ``bus_rates.json``: per robot, the median of each rate.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .errors import OmmpError
from .geometry import Pose2D
from .gridmap import GridMap
from .scenario import RobotSpec, Scenario
from .sim.metrics import SafetyMonitor, build_summary, polyline_length, quantiles_ms
from .sim.output import TrajectoryWriter, prepare, write_summary

SAMPLE_S = 0.05  # trajectories.csv spacing [s] (the simulator's)
SAFETY_S = 0.01  # separation / contact checks between samples [s]
STALL_S = 10.0  # not arrived and not moved for this long at the end: a deadlock [s]
STALL_M = 0.05  # "not moved": less than this [m]
ARRIVED = 3  # RobotState.ARRIVED
PLAN_STATUS = ("solved", "fallback", "braking", "evading")  # LocalTrajectory.status 0, 1, 2, 3
OVERDUE = 4  # LocalTrajectory.OVERDUE: a forecast while a solve is overdue, not a solve
MSG_DIR = Path(__file__).resolve().parents[2] / "msg"


class BagError(OmmpError):
    """A bag cannot be read or holds no usable fleet."""


def typestore(msg_dir: Optional[Path] = None):
    """A ROS 1 Noetic typestore with the package's messages registered (from ``msg/``)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS1_NOETIC)
    types: Dict = {}
    folder = Path(msg_dir or MSG_DIR)
    files = sorted(folder.glob("*.msg"))
    if not files:
        raise BagError(f"{folder}: no message definitions (*.msg) to register")
    for path in files:
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"), f"ommp_ros1/msg/{path.stem}"))
    store.register(types)
    return store


def _decoder(store, conn, cache: Dict[str, object]):
    """The typestore that reads ``conn``: ours, or one with the bag's own definitions when
    the recorded type differs from ours (a bag written before a message gained fields)."""
    if store.generate_msgdef(conn.msgtype)[1] == conn.digest:
        return store
    if conn.digest not in cache:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore
        old = get_typestore(Stores.ROS1_NOETIC)
        old.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        cache[conn.digest] = old
    return cache[conn.digest]


def _open(bag: str | Path):
    from rosbags.rosbag1 import Reader, ReaderError
    path = Path(bag)
    if not path.is_file():
        raise BagError(f"{path}: no such bag file")
    reader = Reader(path)
    try:
        reader.open()
    except ReaderError as err:
        raise BagError(f"{path}: not a readable ROS 1 bag ({err})") from err
    return reader


def _fleets(connections) -> Dict[str, List[str]]:
    """{namespace: [robot ids]} from the bag's ``<ns><id>/state`` RobotState topics."""
    fleets: Dict[str, List[str]] = {}
    for conn in connections:
        if conn.msgtype != "ommp_ros1/msg/RobotState" or not conn.topic.endswith("/state"):
            continue
        head = conn.topic[:-len("/state")]
        ns, _, rid = head.rpartition("/")
        ids = fleets.setdefault(ns + "/", [])
        if rid and rid not in ids:
            ids.append(rid)
    return fleets


def _choose(fleets: Dict[str, List[str]], ns: Optional[str], where: str) -> Tuple[str, List[str]]:
    if not fleets:
        raise BagError(f"{where}: no ommp_ros1/RobotState topics <ns>/<id>/state in the bag")
    if ns is not None:
        key = "/" + ns.strip("/") + "/" if ns.strip("/") else "/"
        if key not in fleets:
            raise BagError(f"{where}: no fleet in namespace {key}; the bag has {', '.join(sorted(fleets))}")
        return key, fleets[key]
    if len(fleets) > 1:
        raise BagError(f"{where}: several fleets ({', '.join(sorted(fleets))}); choose one with --ns")
    key = next(iter(fleets))
    return key, fleets[key]


def bag_fleet(bag: str | Path, ns: Optional[str] = None) -> Tuple[str, List[str]]:
    """(namespace, robot ids) of the fleet recorded in ``bag`` (``ns`` picks one of several)."""
    reader = _open(bag)
    try:
        return _choose(_fleets(reader.connections), ns, str(bag))
    finally:
        reader.close()


@dataclass
class RobotTrack:
    """What the bag says about one robot; times are bag times [s]."""

    id: str
    poses: List[Tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, theta
    truth: List[Tuple[float, float, float, float]] = field(default_factory=list)
    wheels: List[Tuple[float, float, float]] = field(default_factory=list)  # t, v_right, v_left
    arrived_t: Optional[float] = None
    paths: List[Tuple[float, int, bool, np.ndarray]] = field(default_factory=list)  # t, rev, replanned, xy
    radius: Optional[float] = None
    rates: Dict[str, List[Tuple[float, float]]] = field(default_factory=dict)  # rate_0x...: (t, Hz)
    # per solve: stamp [s], status, NLP wall [s], CPU [s], cycle [s], missed periods, period [s]
    solves: List[Tuple[float, int, float, float, float, int, float]] = field(default_factory=list)
    overdue: List[float] = field(default_factory=list)  # stamps of OVERDUE forecasts (not solves)


@dataclass
class BagData:
    """One fleet's tracks, its map (if recorded) and the bag's time span [s]."""

    path: str
    namespace: str
    robots: List[RobotTrack]
    grid: Optional[GridMap]
    start_s: float
    end_s: float


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _grid(msg, where: str) -> GridMap:
    data = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
    origin = msg.info.origin
    return GridMap(data=data.copy(), resolution=float(msg.info.resolution),
                   origin=(origin.position.x, origin.position.y, _yaw(origin.orientation)), source=where)


def _take(track: RobotTrack, kind: str, t: float, msg) -> None:
    if kind == "state":
        track.poses.append((t, msg.pose.x, msg.pose.y, msg.pose.theta))
        track.wheels.append((t, msg.v_right, msg.v_left))
        if msg.status == ARRIVED and track.arrived_t is None:
            track.arrived_t = t
    elif kind == "true_pose":
        p = msg.pose
        track.truth.append((t, p.position.x, p.position.y, _yaw(p.orientation)))
    elif kind == "weighted_path":
        xy = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.path.poses]).reshape(-1, 2)
        if not track.paths or track.paths[-1][1] != msg.revision:
            track.paths.append((t, int(msg.revision), bool(msg.replanned), xy))
    elif kind == "local_trajectory":
        if msg.radius > 0.0:
            track.radius = float(msg.radius)
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if int(getattr(msg, "status", 0)) == OVERDUE:
            track.overdue.append(stamp)
        elif hasattr(msg, "cycle_time"):  # absent from bags recorded before the solve figures
            track.solves.append((stamp, int(msg.status),
                                 msg.solve_time, msg.cpu_time, msg.cycle_time, int(msg.missed_periods),
                                 msg.period))


def driver_robot(name: str, ns: str) -> str:
    """The robot id of a base driver's DiagnosticStatus ``name`` in fleet ``ns`` ('' if none).

    The driver names its status after its node, ``<ns><id>/base_driver``; bags
    recorded before that have ``<id> base_driver`` (no namespace).
    """
    if name.endswith("/base_driver"):
        parent, _, rid = name[:-len("/base_driver")].rpartition("/")
        return rid if parent + "/" == ns else ""
    return name[:-len(" base_driver")] if name.endswith(" base_driver") else ""


def _take_rates(tracks: Dict[str, RobotTrack], ns: str, t: float, msg) -> None:
    """The frame rates a base driver reports (keys ``rate_0x...``), at bag time ``t`` [s]."""
    for status in msg.status:
        rid = driver_robot(status.name, ns)
        if rid not in tracks:
            continue
        for kv in status.values:
            if kv.key.startswith("rate_0x"):
                try:
                    tracks[rid].rates.setdefault(kv.key, []).append((t, float(kv.value)))
                except ValueError:
                    continue


def bus_rates(data: BagData) -> Dict[str, Dict[str, float]]:
    """Per robot, the median of every frame rate its driver reported [Hz] (e.g. rate_0x111_hz)."""
    return {t.id: {k: round(float(np.median([hz for _, hz in v])), 2) for k, v in sorted(t.rates.items())}
            for t in data.robots if t.rates}


def _share(on_time: int, periods: int) -> Optional[float]:
    return round(on_time / periods, 5) if periods else None


def _solve_block(rows: np.ndarray) -> Dict[str, object]:
    """Figures of solves ``rows`` (columns as RobotTrack.solves); see solve_figures."""
    late = rows[:, 4] > rows[:, 6] + 1e-9
    reused = (rows[:, 1] == 0) & (rows[:, 2] == 0.0)  # a late answer driven a period later: no solve ran
    missed = int(rows[:, 5].sum())
    return {"solves": int(len(rows)), "late": int(late.sum()), "reused_late": int(reused.sum()),
            "missed_periods": missed,
            "within_period": _share(int((~late & ~reused).sum()), len(rows) + missed),
            "fallbacks": int((rows[:, 1] != 0).sum()),
            "solve_ms": quantiles_ms(rows[:, 2]), "cpu_ms": quantiles_ms(rows[:, 3]),
            "cycle_ms": quantiles_ms(rows[:, 4])}


def _in_window(solves, start_s: float, end_s: float) -> np.ndarray:
    """Rows of ``solves`` stamped in [start_s, end_s], by stamp; the first one's missed periods
    are cut to those after ``start_s`` (they lie between the previous solve and it)."""
    rows = np.array(sorted(r for r in solves if start_s <= r[0] <= end_s), dtype=float).reshape(-1, 7)
    if len(rows) and math.isfinite(start_s):
        rows[0, 5] = min(rows[0, 5], math.floor((rows[0, 0] - start_s) / rows[0, 6] + 1e-9))
    return rows


def solve_figures(data: BagData, start_s: float = -math.inf, end_s: float = math.inf) -> Optional[dict]:
    """The local planners' period figures of solves stamped in [start_s, end_s] (bag time [s]).

    A solve is on time when its plan was published within its period (``cycle_time
    <= period``); ``within_period`` is the share of on-time solves among all the
    periods: solves plus ``missed_periods`` (periods in which no solve started).
    ``reused_late`` counts the periods that drove a late answer re-checked (solved, with
    no solve time): they are not on time.
    ``fallbacks`` counts plans not solved (fallback, braking, evading), ``statuses``
    each kind; ``overdue_forecasts`` the trajectories published while a solve was
    overdue (the last plan slowed; not solves); ``solve_ms`` is the NLP wall time, ``cpu_ms`` its CPU time, ``cycle_ms``
    the time from the period's scheduled start to publication. Fleet-wide figures,
    then ``robots`` per robot. None if the bag has no solve figures.
    """
    per = {t.id: _in_window(t.solves, start_s, end_s) for t in data.robots}
    if not any(len(rows) for rows in per.values()):
        return None
    rows = np.concatenate([r for r in per.values() if len(r)])
    out = {"period_ms": round(float(np.median(rows[:, 6])) * 1e3, 3), **_solve_block(rows)}
    out["statuses"] = {name: int((rows[:, 1] == k).sum()) for k, name in enumerate(PLAN_STATUS)}
    out["overdue_forecasts"] = sum(1 for t in data.robots for s in t.overdue if start_s <= s <= end_s)
    out["robots"] = {rid: _solve_block(r) for rid, r in per.items() if len(r)}
    return out


def read_bag(bag: str | Path, ns: Optional[str] = None) -> BagData:
    """Read one fleet's tracks from ``bag``.

    Raises:
        BagError: missing or unreadable bag, no fleet, an unknown or ambiguous namespace.
    """
    store = typestore()
    reader = _open(bag)
    try:
        ns, ids = _choose(_fleets(reader.connections), ns, str(bag))
        tracks = {rid: RobotTrack(rid) for rid in ids}
        wanted, grid = {}, None
        kinds = ("state", "true_pose", "weighted_path", "local_trajectory")
        for conn in reader.connections:
            head, _, kind = conn.topic.rpartition("/")
            parent, _, rid = head.rpartition("/")
            if parent + "/" == ns and rid in tracks and kind in kinds:
                wanted[conn.id] = (tracks[rid], kind)
            elif conn.topic == ns + "map" and conn.msgtype == "nav_msgs/msg/OccupancyGrid":
                wanted[conn.id] = (None, "map")
            elif conn.topic == "/diagnostics" and conn.msgtype == "diagnostic_msgs/msg/DiagnosticArray":
                wanted[conn.id] = (None, "diagnostics")
        conns = [c for c in reader.connections if c.id in wanted]
        cache: Dict[str, object] = {}
        stores = {c.id: _decoder(store, c, cache) for c in conns}
        for conn, stamp, raw in reader.messages(connections=conns):
            msg = stores[conn.id].deserialize_ros1(raw, conn.msgtype)
            track, kind = wanted[conn.id]
            if kind == "map":
                grid = _grid(msg, f"{bag}:{conn.topic}")
            elif kind == "diagnostics":
                _take_rates(tracks, ns, stamp * 1e-9, msg)
            else:
                _take(track, kind, stamp * 1e-9, msg)
        start, end = reader.start_time * 1e-9, reader.end_time * 1e-9
    finally:
        reader.close()
    return BagData(str(bag), ns, list(tracks.values()), grid, start, end)


@dataclass
class BagRobot:
    """A robot as ``sim.metrics.build_summary`` and ``sim.plots`` read it."""

    spec: RobotSpec
    arrived_at: Optional[float]
    path_length_m: Optional[float]
    replans: int
    solve_s: List[float] = field(default_factory=list)  # NLP wall times [s] (none in an old bag)
    fallbacks: int = 0  # plans not solved

    @property
    def id(self) -> str:
        return self.spec.id


@dataclass
class BagRun:
    """A recorded run in the shape of ``sim.fleet.SimResult``."""

    scenario: Scenario
    robots: List[BagRobot]
    end_time_s: float
    stop_reason: str
    deadlock: Optional[dict]
    safety: SafetyMonitor
    wall_s: float
    sample_times: np.ndarray
    samples: np.ndarray  # (m, n, 5): x, y, v_r, v_l, theta
    separation: np.ndarray


def _interp(times: np.ndarray, rows: Sequence[Tuple[float, ...]], n: int) -> np.ndarray:
    """Columns 1.. of ``rows`` (t first) at ``times``, held before the first and after the last."""
    if not rows:
        return np.full((len(times), n), np.nan)
    arr = np.asarray(rows, dtype=float)
    return np.stack([np.interp(times, arr[:, 0], arr[:, k]) for k in range(1, n + 1)], axis=1)


def _states(track: RobotTrack, times: np.ndarray) -> np.ndarray:
    """(m, 5) [x, y, v_r, v_l, theta] of one robot at ``times`` (bag time [s])."""
    rows = track.truth or track.poses
    if rows:
        arr = np.asarray(rows, dtype=float)
        arr[:, 3] = np.unwrap(arr[:, 3])  # interpolate headings across +-pi
        rows = [tuple(r) for r in arr]
    pose = _interp(times, rows, 3)
    wheels = _interp(times, track.wheels, 2)
    wheels[np.isnan(wheels)] = 0.0
    return np.column_stack([pose[:, 0], pose[:, 1], wheels[:, 0], wheels[:, 1], pose[:, 2]])


def _spec(track: RobotTrack, states: np.ndarray, given: Optional[RobotSpec]) -> RobotSpec:
    if given is not None:
        return given
    start = Pose2D(*(float(v) for v in states[0, [0, 1, 4]])) if len(states) else Pose2D(0.0, 0.0)
    goal = start
    if track.paths and len(track.paths[-1][3]):
        end = track.paths[-1][3][-1]
        goal = Pose2D(float(end[0]), float(end[1]))
    return RobotSpec(track.id, start, goal)


def _deadlock(data: BagData, times: np.ndarray, states: np.ndarray, arrived) -> Optional[dict]:
    """Robots not arrived that moved less than STALL_M in the last STALL_S of the bag."""
    if len(times) < 2 or times[-1] - times[0] < STALL_S:
        return None
    k = int(np.searchsorted(times, times[-1] - STALL_S))
    moved = np.hypot(*(states[-1, :, :2] - states[k, :, :2]).T)
    stuck = [t.id for i, t in enumerate(data.robots) if arrived[i] is None and moved[i] < STALL_M]
    return {"t": round(float(times[-1] - times[0]), 3), "robots": stuck} if stuck else None


def build_run(data: BagData, scenario: Optional[Scenario] = None) -> BagRun:
    """Turn a fleet's tracks into a SimResult-shaped run (samples every SAMPLE_S from time 0)."""
    firsts = [t.paths[0][0] for t in data.robots if t.paths]
    t0 = min(firsts) if firsts else data.start_s
    times = np.arange(t0, data.end_s + 1e-9, SAMPLE_S)
    states = np.stack([_states(t, times) for t in data.robots], axis=1) if len(times) else \
        np.zeros((0, len(data.robots), 5))
    radius = scenario.robot_radius if scenario else next(
        (t.radius for t in data.robots if t.radius), 0.35)
    grid = scenario.map if scenario else data.grid
    if grid is None:
        raise BagError(f"{data.path}: no {data.namespace}map in the bag; name the scenario "
                       f"(--scenario or --map/--robots)")
    specs = {r.id: r for r in scenario.robots} if scenario else {}
    robots, arrived = [], []
    for i, track in enumerate(data.robots):
        at = None if track.arrived_t is None else max(track.arrived_t - t0, 0.0)
        arrived.append(at)
        length = polyline_length(track.paths[0][3]) if track.paths else None
        replans = sum(1 for _, _, replanned, _ in track.paths[1:] if replanned)
        robots.append(BagRobot(_spec(track, states[:, i], specs.get(track.id)), at, length, replans,
                               [r[2] for r in track.solves], sum(1 for r in track.solves if r[1] != 0)))
    safety = SafetyMonitor([t.id for t in data.robots], radius, grid)
    separation = _check(safety, data, times)
    name = scenario.name if scenario else Path(data.path).stem
    map_path = scenario.map_path if scenario else f"{data.path}:{data.namespace}map"
    scen = Scenario(name, grid, tuple(r.spec for r in robots), radius, map_path,
                    scenario.robots_path if scenario else data.path)
    return BagRun(scen, robots, float(times[-1] - t0) if len(times) else 0.0, "end of bag",
                  _deadlock(data, times, states, arrived), safety, data.end_s - data.start_s,
                  times - t0, states, separation)


def _check(safety: SafetyMonitor, data: BagData, times: np.ndarray) -> np.ndarray:
    """Feed the safety monitor every SAFETY_S; return the per-sample-window smallest separation."""
    if len(times) == 0:
        return np.zeros(0)
    fine = np.arange(times[0], times[-1] + 1e-9, SAFETY_S)
    xy = np.stack([_states(t, fine)[:, :2] for t in data.robots], axis=1)
    window = np.searchsorted(times, fine, side="left")
    out = np.full(len(times), np.inf)
    for k in range(len(fine)):
        safety.tick(float(fine[k] - times[0]), xy[k])
        out[min(window[k], len(times) - 1)] = min(out[min(window[k], len(times) - 1)],
                                                  safety.take_window())
    return out[1:]


def write_report(bag: str | Path, out_dir: str | Path, ns: Optional[str] = None,
                 scenario: Optional[Scenario] = None, plots: bool = True) -> Dict[str, object]:
    """Read ``bag`` and write trajectories.csv, summary.json (and the plots) to ``out_dir``.

    Returns:
        the summary document.
    """
    wall = time.perf_counter()
    out = prepare(out_dir)
    data = read_bag(bag, ns)
    run = build_run(data, scenario)
    writer = TrajectoryWriter(out / "trajectories.csv", [r.id for r in run.robots])
    try:
        for t, states in zip(run.sample_times, run.samples):
            writer.write(float(t), states)
    finally:
        writer.close()
    summary = build_summary(run, wall_s=run.wall_s)
    solves = solve_figures(data)
    if solves is None:
        summary["fallbacks"] = None  # a bag from before the solve figures: unknown, not 0
    write_summary(out / "summary.json", summary)
    with open(out / "solves.json", "w", encoding="utf-8") as stream:
        json.dump(solves, stream, indent=2)
    if plots:
        from .sim.plots import write_all
        write_all(run, out)
    rates = bus_rates(data)
    with open(out / "bus_rates.json", "w", encoding="utf-8") as stream:
        json.dump(rates, stream, indent=2)
    summary["bus_rates"], summary["solves"] = rates, solves
    summary["report_s"] = round(time.perf_counter() - wall, 3)
    return summary
