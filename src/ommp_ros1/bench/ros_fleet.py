"""``bench ros_fleet``: how many robots this machine runs over ROS in real time.

For each N of ``--robots`` (default 2 4 6 8) it brings up the whole stack as
``make demo`` does -- ``roslaunch ommp_ros1 fleet.launch scenario:=S robots:=N``,
headless, on its own master port and loopback CAN bus port, with a fresh
ROS_HOME and ROS_HOSTNAME=127.0.0.1 -- waits until every robot's planner is
running (it publishes local trajectories; a robot whose NLP is still being
prepared is up but stopped, without them), records the fleet's bag for
``--duration`` seconds more, stops the fleet and reads the bag
(``ommp_ros1.report``, no rospy; the window starts at the last robot's first
solved plan). Per N it prints:

* within: the share of local solve periods whose plan was published within the
  period (1 / solve_hz = 50 ms), over every robot's periods in the window
  (``report.solve_figures``: late solves and periods without a solve count as
  misses); ``en route`` the same for solves before each robot arrived (after
  arriving the NLP is trivial);
* solve ms: NLP wall time median / p95 / max; cycle ms: period start to publication;
* fallbacks: plans not solved (fallback, braking, evading);
* 0x111 [Hz]: the drivers' reported command-frame rate (``/diagnostics``, 1-s
  windows), the lowest and highest bus mean, and the lowest and highest window;
* load: CPU used by the fleet's processes (cores), the machine's busy share
  (all processes, other users' included) and its 1-min load average.

Deadlines slip at the first N whose share is below 99 % or whose lowest or
highest bus mean is outside 200 Hz +- 1 %; the bench says which. Bags, logs and
the JSON stay in ``--keep`` (default ``out/bench/ros_fleet_<time>``); ``--out``
(or ``--json``, for ``bench all``) writes the figures as JSON.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import signal
import socket
import subprocess
import time
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from ..errors import OmmpError
from ..report import BagData, RobotTrack, read_bag, solve_figures
from ..scenario import load_named

HELP = "the fleet over ROS for N = 2, 4, 6, 8 robots: solves within their period, 0x111 rates, load"

ROOT = Path(__file__).resolve().parents[3]
TARGET_SHARE = 0.99  # the ">= 99 % of local solves within their period"
TARGET_HZ, TARGET_TOL = 200.0, 0.01  # 0x111 at 200 Hz +- 1 %
_MARGIN_S = 3.0  # recorded beyond the window [s]
_UP = re.compile(r"fleet_spawner: robot (\S+) is up")
_DOWN = re.compile(r"fleet_spawner: robot ([^\s:]+)(?: did not come up|: .*the robot is stopped)")


class BenchError(OmmpError):
    """A fleet run of the benchmark failed (names N and why)."""


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench ros_fleet``."""
    parser.add_argument("--robots", type=int, nargs="+", default=[2, 4, 6, 8], help="fleet sizes N")
    parser.add_argument("--duration", type=float, default=40.0,
                        help="recorded seconds after the robots start moving (default 40)")
    parser.add_argument("--scenario", default="warehouse", help="shipped scenario (default warehouse)")
    parser.add_argument("--start-limit", type=float, default=900.0,
                        help="seconds the robots may take to come up (default 900)")
    parser.add_argument("--keep", default="", help="folder for bags and logs (default out/bench/ros_fleet_<time>)")
    parser.add_argument("--out", "--json", dest="json", metavar="FILE", help="write the figures as JSON")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _cpu_times() -> tuple:
    """(busy, total) jiffies of the whole machine (/proc/stat)."""
    with open("/proc/stat", encoding="ascii") as stream:
        fields = [int(v) for v in stream.readline().split()[1:]]
    idle = fields[3] + fields[4]  # idle + iowait
    return sum(fields) - idle, sum(fields)


def _processes() -> Dict[int, tuple]:
    """{pid: (parent pid, user + system CPU jiffies)} of the machine's live processes (/proc)."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as stream:
                fields = stream.read().rsplit(")", 1)[1].split()  # after "(comm)": state ppid ... utime stime
        except OSError:
            continue  # it ended meanwhile
        out[int(entry)] = (int(fields[1]), int(fields[11]) + int(fields[12]))
    return out


def descendants(root: int, table: Optional[Dict[int, tuple]] = None) -> List[int]:
    """``root`` and every process below it (roslaunch gives each node its own session)."""
    table = _processes() if table is None else table
    children: Dict[int, List[int]] = {}
    for pid, (ppid, _) in table.items():
        children.setdefault(ppid, []).append(pid)
    found, todo = [], [root]
    while todo:
        pid = todo.pop()
        found.append(pid)
        todo += children.get(pid, [])
    return found


def _tree_cpu_s(root: int) -> float:
    """CPU seconds used so far by ``root`` and its live descendants (the fleet)."""
    table = _processes()
    return sum(table[p][1] for p in descendants(root, table) if p in table) / os.sysconf("SC_CLK_TCK")


class FleetRun:
    """One ``fleet.launch`` of N robots in its own session, master and bus ports, and folder."""

    def __init__(self, scenario: str, robots: int, folder: Path, start_limit_s: float) -> None:
        self.robots, self.folder, self.start_limit = robots, folder, start_limit_s
        self.bag, self.log = folder / "fleet.bag", folder / "launch.log"
        ros_home = folder / "ros"
        (ros_home / "log").mkdir(parents=True, exist_ok=True)
        port = _free_port()
        self.env = dict(os.environ, ROS_HOME=str(ros_home), ROS_LOG_DIR=str(ros_home / "log"),
                        ROS_HOSTNAME="127.0.0.1", ROS_MASTER_URI=f"http://127.0.0.1:{port}")
        self.command = (f"source scripts/env.sh && exec roslaunch -p {port} ommp_ros1 fleet.launch "
                        f"scenario:={scenario} robots:={robots} can_port:={_free_port()} viz:=false "
                        f"record:={self.bag} startup_timeout:={start_limit_s:.0f}")
        self.proc: Optional[subprocess.Popen] = None
        self.started = 0.0

    def start(self) -> None:
        self.started = time.monotonic()
        with open(self.log, "w", encoding="utf-8") as log:
            self.proc = subprocess.Popen(["bash", "-c", self.command], cwd=ROOT, env=self.env, stdout=log,
                                         stderr=subprocess.STDOUT, start_new_session=True)

    def failures(self) -> List[str]:
        """The spawner's reports of robots that died or never came up, so far."""
        return [m.group(0) for m in _DOWN.finditer(self.log.read_text(encoding="utf-8", errors="replace"))]

    def wait_up(self) -> float:
        """Seconds until every robot is up; BenchError if one fails, the launch ends or time runs out."""
        began = time.monotonic()
        while time.monotonic() - began < self.start_limit:
            text, failed = self.log.read_text(encoding="utf-8", errors="replace"), self.failures()
            if failed:
                raise BenchError(f"N = {self.robots}: {failed[0]}; see {self.log}")
            if self.proc.poll() is not None:
                raise BenchError(f"N = {self.robots}: roslaunch ended ({self.proc.returncode}); see {self.log}")
            if len(set(_UP.findall(text))) >= self.robots:
                return time.monotonic() - began
            time.sleep(0.5)
        raise BenchError(f"N = {self.robots}: not every robot up after {self.start_limit:.0f} s; see {self.log}")

    def wait_planning(self, ids: List[str]) -> None:
        """Until each robot has published a local trajectory (rostopic, one per robot; retried if it
        fails, e.g. while the messages are being rebuilt). Not a solved one: a robot may solve for
        a few seconds before a slow rostopic listens, then only fall back (seen with N = 6)."""
        waits = " ".join(f"until rostopic echo -n 1 /{rid}/local_trajectory >/dev/null 2>&1; do sleep 1; done &"
                         for rid in ids)
        watch = subprocess.Popen(["bash", "-c", f"source scripts/env.sh || exit 1; {waits} wait"], cwd=ROOT,
                                 env=self.env, stdout=subprocess.DEVNULL, start_new_session=True)
        try:
            code = watch.wait(timeout=self.start_limit)
        except subprocess.TimeoutExpired:
            raise BenchError(f"N = {self.robots}: not every robot planning after {self.start_limit:.0f} s; "
                             f"see {self.log}") from None
        finally:
            if watch.poll() is None:  # timed out or interrupted: end the watchers this call started
                os.killpg(watch.pid, signal.SIGKILL)
                watch.wait()
        if code:
            raise BenchError(f"N = {self.robots}: cannot watch the robots (scripts/env.sh failed: {code})")

    def stop(self) -> None:
        """SIGINT to roslaunch (it stops its nodes, the bag is closed), then the session if needed."""
        if self.proc is None or self.proc.poll() is not None:
            return
        left = descendants(self.proc.pid)
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            for pid in left:  # the processes this run started, by id, nothing else
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            self.proc.wait()


def _start_time(data: BagData) -> Optional[float]:
    """Stamp [s] of the last robot's first solved plan: from then on every planner runs."""
    firsts = [min((r[0] for r in t.solves if r[1] == 0), default=None) for t in data.robots]
    return None if not firsts or None in firsts else max(firsts)


def _en_route(data: BagData) -> BagData:
    """The same bag with each robot's solves after its arrival left out."""
    robots = []
    for t in data.robots:
        until = math.inf if t.arrived_t is None else t.arrived_t
        robots.append(RobotTrack(t.id, arrived_t=t.arrived_t, solves=[r for r in t.solves if r[0] <= until]))
    return BagData(data.path, data.namespace, robots, data.grid, data.start_s, data.end_s)


def _rates(data: BagData, start: float, end: float) -> Dict[str, Optional[float]]:
    """0x111 rates [Hz] the drivers reported in [start, end]: bus means and single windows."""
    per_bus = [[hz for t, hz in track.rates.get("rate_0x111_hz", []) if start <= t <= end]
               for track in data.robots]
    means = [float(np.mean(v)) for v in per_bus if v]
    every = [hz for v in per_bus for hz in v]
    return {"buses": len(means), "mean_min_hz": round(min(means), 2) if means else None,
            "mean_max_hz": round(max(means), 2) if means else None,
            "window_min_hz": round(min(every), 1) if every else None,
            "window_max_hz": round(max(every), 1) if every else None}


def measure(data: BagData, duration_s: float) -> dict:
    """The figures of one recorded run (see module doc), from the bag alone."""
    start = _start_time(data)
    if start is None:
        raise BenchError(f"{data.path}: not every robot published a solved local trajectory "
                         f"(with solve figures)")
    end = min(start + duration_s, data.end_s)
    solves = solve_figures(data, start, end)
    route = solve_figures(_en_route(data), start, end)
    arrived = sum(1 for t in data.robots if t.arrived_t is not None and t.arrived_t <= end)
    return {"window_s": round(end - start, 2), "arrived": arrived, "solves": solves,
            "en_route_within": None if route is None else route["within_period"],
            "rate_0x111": _rates(data, start, end)}


def slipped(fig: dict) -> List[str]:
    """Why this run misses the real-time targets ([] if it meets them)."""
    why = []
    share = fig["solves"]["within_period"]
    if share is None or share < TARGET_SHARE:
        why.append(f"{share * 100:.1f} % of solves within their period" if share is not None else "no solves")
    rates = fig["rate_0x111"]
    low, high = TARGET_HZ * (1 - TARGET_TOL), TARGET_HZ * (1 + TARGET_TOL)
    if rates["mean_min_hz"] is None or rates["mean_min_hz"] < low or rates["mean_max_hz"] > high:
        why.append(f"0x111 bus means {rates['mean_min_hz']}-{rates['mean_max_hz']} Hz")
    why += fig.get("robot_failures", [])
    return why


def _run_one(args: argparse.Namespace, n: int, folder: Path) -> dict:
    run = FleetRun(args.scenario, n, folder, args.start_limit)
    run.start()
    try:
        up_s = run.wait_up()
        run.wait_planning([r.id for r in load_named(args.scenario, n).robots])
        planning_s = time.monotonic() - run.started
        (busy0, cpu0), fleet0, wall0 = _cpu_times(), _tree_cpu_s(run.proc.pid), time.monotonic()
        time.sleep(args.duration + _MARGIN_S)
        (busy1, cpu1), fleet1, wall1 = _cpu_times(), _tree_cpu_s(run.proc.pid), time.monotonic()
        load1, died = os.getloadavg()[0], run.failures()
    finally:
        run.stop()
    if not run.bag.is_file():
        raise BenchError(f"N = {n}: no bag {run.bag} (rosbag did not close it); see {run.log}")
    fig = measure(read_bag(run.bag, "/"), args.duration)
    fig.update({"robots": n, "up_s": round(up_s, 1), "planning_s": round(planning_s, 1), "robot_failures": died,
                "load": {"fleet_cores": round((fleet1 - fleet0) / (wall1 - wall0), 2),
                         "machine_busy": round((busy1 - busy0) / max(cpu1 - cpu0, 1), 3),
                         "loadavg_1min": round(load1, 2), "cores": os.cpu_count()}})
    return fig


def _ms(q: dict) -> str:
    return "/".join("-" if q[k] is None else f"{q[k]:.1f}" for k in ("median", "p95", "max"))


def _pct(value: Optional[float]) -> str:
    return "-" if value is None else f"{value * 100:.2f}%"


def _row(fig: dict) -> str:
    s, r, load = fig["solves"], fig["rate_0x111"], fig["load"]
    return (f"{fig['robots']:>2} {fig['window_s']:>6.1f} {fig['arrived']:>3}/{fig['robots']:<3} "
            f"{s['solves']:>6} {_pct(s['within_period']):>8} {_pct(fig['en_route_within']):>8} "
            f"{s['late']:>5} {s['missed_periods']:>6} {_ms(s['solve_ms']):>16} {_ms(s['cycle_ms']):>17} "
            f"{s['fallbacks']:>5} {r['mean_min_hz']!s:>7}-{r['mean_max_hz']!s:<7} "
            f"{r['window_min_hz']!s:>6}-{r['window_max_hz']!s:<6} {load['fleet_cores']:>5.2f} "
            f"{load['machine_busy'] * 100:>5.1f}% {load['loadavg_1min']:>5.2f}")


_HEAD = (f"{'N':>2} {'window':>6} {'arrived':<7} {'solves':>6} {'within':>8} {'en route':>8} {'late':>5} "
         f"{'missed':>6} {'solve ms m/p95/max':>16} {'cycle ms m/p95/max':>17} {'fallb':>5} "
         f"{'0x111 bus means':>15} {'0x111 windows':>13} {'fleet':>5} {'busy':>6} {'load1':>5}")


def run(args: argparse.Namespace) -> int:
    """Run the fleets one after the other and print one row per N."""
    if args.duration <= 0 or any(n < 1 for n in args.robots):
        raise SystemExit("bench ros_fleet: --duration must be > 0 and every N >= 1")
    for n in args.robots:
        load_named(args.scenario, n)  # a bad scenario or count fails before any launch
    # absolute: the nodes run in ROS_HOME, and the bag and logs are named from there
    keep = Path(args.keep or ROOT / "out" / "bench" / time.strftime("ros_fleet_%Y%m%d_%H%M%S")).resolve()
    print(f"{args.scenario}, N = {' '.join(map(str, args.robots))}, {args.duration:.0f} s from the last robot's "
          f"first solved plan; {os.cpu_count()} cores; bags and logs in {keep}")
    print(_HEAD, flush=True)
    figures, first_slip, failed = [], None, []
    for n in args.robots:
        try:
            fig = _run_one(args, n, keep / f"n{n}")
        except BenchError as err:
            print(f"{n:>2} failed: {err}", flush=True)
            failed.append({"robots": n, "error": str(err)})
            continue
        figures.append(fig)
        fig["slipped"] = slipped(fig)
        print(_row(fig), flush=True)
        if fig["slipped"] and first_slip is None:
            first_slip = n
    for fig in figures:
        if fig["slipped"]:
            print(f"N = {fig['robots']}: deadlines slip: {'; '.join(fig['slipped'])}")
    held = [f["robots"] for f in figures if not f["slipped"] and (first_slip is None or f["robots"] < first_slip)]
    if first_slip is None:
        print(f"deadlines held for every N measured (largest {max(held)})" if held else "nothing measured")
    else:
        print(f"deadlines first slip at N = {first_slip}" + (f"; held up to N = {max(held)}" if held else ""))
    doc = {"scenario": args.scenario, "duration_s": args.duration, "target_share": TARGET_SHARE,
           "first_slip": first_slip, "runs": figures, "failed": failed}
    if args.json:
        with open(args.json, "w", encoding="utf-8") as stream:
            json.dump(doc, stream, indent=2)
    with open(keep / "ros_fleet.json", "w", encoding="utf-8") as stream:
        json.dump(doc, stream, indent=2)
    return 1 if failed else 0
