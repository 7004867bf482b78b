"""``fleet_spawner``: start one ``robot.launch`` per robot of a scenario, and watch them.

roslaunch XML cannot loop over a robots file, so this node reads the scenario,
writes one ``<include file="robot.launch">`` per robot (inside the spawner's own
namespace, so two fleets on one master never mix) and runs them all through the
roslaunch Python API. It then reports, per robot, whether it came up (its
``state`` topic publishes within ``~startup_timeout_s``) and any of its
processes that died, with the exit code, on ``/diagnostics`` and in the log.
A dead robot is left stopped (its driver's watchdog zeroes the base); the
others go on.

Parameters:
    ~scenario (str) | ~map (str) + ~robots_file (str): the fleet; ~robots_count
        (int, 0 = all) keeps the first N robots.
    ~robot_launch (str): the per-robot launch file (default: the package's robot.launch).
    ~robot_args (dict): extra ``<arg>`` values for every robot (sim, model, can_port, ...).
    ~startup_timeout_s (float, 60): how long a robot may take to publish ``state``.
    ~global_planner (bool, true): also start the fleet's ``global_planner``, given a
        robots file of exactly the spawned robots (it has no count parameter of its
        own); ~planner_config (str): its YAML (default config/global_planner.yaml).
    ~spawn_robots (bool, true): false on a lab host whose robots run robot.launch
        themselves (then only the global planner, the recording and the watch run here).
    ~can_port (int, 0): when not 0, also start the loopback CAN bus (can_bus) on this port.
    ~precompile (bool, true): build (or find in the cache) the local planners' compiled NLP
        once, before the robots start, instead of every robot compiling it at once;
        ~local_planner_config (str): their YAML (default config/local_planner.yaml).
    ~fake_fleet (bool, true): with robot_args sim, all fake bases run in one ``fake_fleet``
        process (half the CPU of a ``fake_base`` node per robot); false: one per robot.
    ~sim_nice (int, 10): with robot_args sim, the local planners and the bag recorder run at
        this niceness, their scheduler groups too (``nice_prefix``), so the simulated bases and
        their drivers (hardware on a real robot) are not starved when the planners overload the
        machine (0 = as started).
    ~record (str, ""): a bag file to record the fleet's topics to (RECORDED_TOPICS).
Publishes:
    /diagnostics (diagnostic_msgs/DiagnosticArray): one status per robot, 1 Hz.
"""
from __future__ import annotations

import contextlib
import io
import os
import threading
from pathlib import Path
from typing import Any, Dict, List, Mapping, Sequence, Tuple
from xml.sax.saxutils import escape, quoteattr

import roslaunch
import roslaunch.parent
import roslaunch.pmon
import roslaunch.rlutil
import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..can.broker import DEFAULT_PORT, client_params
from ..errors import OmmpError, ScenarioError
from ..geometry import Pose2D
from ..scenario import (RobotSpec, load_named, load_robots, load_scenario, robots_to_yaml,
                        shipped_paths)
from . import logbridge


def fleet_robots() -> Tuple[List[RobotSpec], float]:
    """The fleet's robots and radius [m] from this node's private parameters.

    ``~robots`` (a list of ids) wins; else ``~robots_file`` (checked against
    ``~map`` when given); else the shipped ``~scenario``. ``~robots_count`` keeps
    the first N.

    Raises:
        ScenarioError: no fleet given, a bad file, or a count larger than the fleet.
    """
    count = int(rospy.get_param("~robots_count", 0)) or None
    ids = rospy.get_param("~robots", None)
    if isinstance(ids, list) and ids:
        robots = [RobotSpec(str(i), Pose2D(0.0, 0.0), Pose2D(0.0, 0.0)) for i in ids]
        return robots[:count] if count else robots, float(rospy.get_param("~robot_radius", 0.35))
    robots_file = rospy.get_param("~robots_file", "") or ""
    map_file = rospy.get_param("~map", "") or ""
    name = rospy.get_param("~scenario", "") or ""
    if robots_file and map_file:
        scenario = load_scenario(map_file, robots_file, robots_count=count)
    elif robots_file:
        robots, radius = load_robots(robots_file)
        return _first(robots, count, robots_file), radius
    elif name:
        scenario = load_named(name, count)
    else:
        raise ScenarioError(f"{rospy.get_name()}: set ~robots, ~robots_file (with ~map) or ~scenario")
    return list(scenario.robots), scenario.robot_radius


RECORDED_TOPICS = ("state", "true_pose", "weighted_path", "global_path", "local_trajectory",
                   "planner_status", "replan_request", "neighbours", "goal", "odom")
# /tf is left out: odom carries the same poses, and a fleet's /tf is much of a bag's size.
FLEET_TOPICS = ("map", "moving_obstacles", "unresponsive_robots", "/diagnostics", "/tf_static")


def _first(robots: List[RobotSpec], count, where: str) -> List[RobotSpec]:
    if count and not 1 <= count <= len(robots):
        raise ScenarioError(f"{where}: asked for {count} robots, the file has {len(robots)}")
    return robots[:count] if count else robots


def robot_launch_xml(robot: RobotSpec, namespace: str, launch_file: str,
                     extra: Mapping[str, Any]) -> str:
    """The launch XML that starts ``robot_launch`` for one robot inside ``namespace``.

    Args:
        robot: the robot (its id and start pose become the id, x, y, yaw args).
        namespace: the fleet's namespace (``/`` or ``/fleet_a/``).
        launch_file: path of robot.launch.
        extra: more ``<arg>`` values (strings, numbers or booleans).
    """
    args = {"id": robot.id, "x": f"{robot.start.x:.6g}", "y": f"{robot.start.y:.6g}",
            "yaw": f"{robot.start.yaw:.6g}"}
    for key, value in extra.items():
        args[str(key)] = str(value).lower() if isinstance(value, bool) else str(value)
    lines = [f"    <arg name={quoteattr(k)} value={quoteattr(v)}/>" for k, v in args.items()]
    return ("<launch>\n"
            f"  <group ns={quoteattr(namespace)}>\n"
            f"  <include file={quoteattr(launch_file)}>\n" + "\n".join(lines) + "\n"
            "  </include>\n  </group>\n</launch>\n")


def node_xml(namespace: str, pkg: str, kind: str, name: str, params: Mapping[str, Any],
             args: str = "", rosparam_files: Mapping[str, str] = (), rosparams: Mapping[str, Any] = (),
             prefix: str = "") -> str:
    """Launch XML of one node inside ``namespace``, with ``<param>``s, ``<rosparam load>``s and
    inline ``<rosparam>`` values (any YAML-able value)."""
    import yaml
    inner = [f"    <rosparam command=\"load\" file={quoteattr(f)} ns={quoteattr(ns)}/>"
             for ns, f in dict(rosparam_files).items()]
    inner += [f"    <rosparam param={quoteattr(k)}>{escape(yaml.safe_dump(v, default_flow_style=True).strip())}"
              "</rosparam>" for k, v in dict(rosparams).items()]
    inner += [f"    <param name={quoteattr(k)} value={quoteattr(str(v))}/>" for k, v in params.items()]
    return (f"<launch>\n  <group ns={quoteattr(namespace)}>\n"
            f"  <node pkg={quoteattr(pkg)} type={quoteattr(kind)} name={quoteattr(name)} "
            f"args={quoteattr(args)} launch-prefix={quoteattr(prefix)} output=\"log\">\n" + "\n".join(inner) +
            "\n  </node>\n  </group>\n</launch>\n")


def record_args(bag: str, ids: Sequence[str], namespace: str) -> str:
    """rosbag record's arguments for the fleet's topics, as absolute names (rosbag stores the
    names it is given, and a report needs the fleet's namespace in them)."""
    topics = [f"{namespace}{rid}/{topic}" for rid in ids for topic in RECORDED_TOPICS]
    topics += [t if t.startswith("/") else namespace + t for t in FLEET_TOPICS]
    return f"-O {bag} " + " ".join(topics)


def subset_file(robots: Sequence[RobotSpec], radius: float, namespace: str) -> str:
    """Write a robots file of exactly ``robots`` under ROS_HOME (for the global planner)."""
    import rospkg
    import yaml
    folder = Path(rospkg.get_ros_home()) / "ommp_ros1"
    folder.mkdir(parents=True, exist_ok=True)
    tag = namespace.strip("/").replace("/", "_") or "root"
    path = folder / f"fleet_{tag}_robots.yaml"
    path.write_text(yaml.safe_dump(robots_to_yaml(robots, radius), sort_keys=False), encoding="utf-8")
    return str(path)


def can_channel(namespace: str, rid: str) -> str:
    """The robot's loopback-bus channel: its id, qualified by the fleet's namespace."""
    tag = namespace.strip("/").replace("/", "_")
    return f"{tag}_{rid}" if tag else rid


def robot_of(process_name: str, ids: Sequence[str], namespace: str) -> str:
    """The robot id a roslaunch process name (``fleet_a/r3/local_planner-2``) belongs to, or ''."""
    prefix = namespace.strip("/")
    name = process_name.strip("/")
    if prefix and name.startswith(prefix + "/"):
        name = name[len(prefix) + 1:]
    head = name.split("/", 1)[0]
    return head if head in ids and "/" in name else ""


class FleetWatch(roslaunch.pmon.ProcessListener):
    """Per-robot health: came up (state seen), and which processes died with which code."""

    def __init__(self, ids: Sequence[str], namespace: str) -> None:
        self.ids, self.namespace = list(ids), namespace
        self.lock = threading.Lock()
        self.up: Dict[str, bool] = {rid: False for rid in ids}
        self.dead: Dict[str, List[str]] = {rid: [] for rid in ids}

    def process_died(self, process_name: str, exit_code) -> None:
        """roslaunch's callback: log which robot lost which node."""
        rid = robot_of(process_name, self.ids, self.namespace)
        node = process_name.rsplit("/", 1)[-1].rsplit("-", 1)[0]
        why = exit_code if isinstance(exit_code, str) else f"{node} exited with code {exit_code}"
        if rid:
            with self.lock:
                self.dead[rid].append(why)
            rospy.logerr("fleet_spawner: robot %s: %s; the robot is stopped, the others go on", rid, why)
        else:
            rospy.logerr("fleet_spawner: %s: %s", process_name.rsplit("-", 1)[0], why)

    def saw_state(self, rid: str) -> None:
        """Mark a robot as up (its state topic published)."""
        with self.lock:
            if not self.up[rid]:
                rospy.loginfo("fleet_spawner: robot %s is up", rid)
            self.up[rid] = True

    def diagnostics(self, stamp: rospy.Time, waited_s: float, timeout_s: float) -> DiagnosticArray:
        """One DiagnosticStatus per robot: OK, starting, or ERROR with the reason."""
        array = DiagnosticArray()
        array.header.stamp = stamp
        with self.lock:
            for rid in self.ids:
                status = DiagnosticStatus(name=f"fleet_spawner: {self.namespace}{rid}", hardware_id=rid)
                if self.dead[rid]:
                    status.level, status.message = DiagnosticStatus.ERROR, "; ".join(self.dead[rid])
                elif self.up[rid]:
                    status.level, status.message = DiagnosticStatus.OK, "running"
                elif waited_s > timeout_s:
                    status.level = DiagnosticStatus.ERROR
                    status.message = f"no state within {timeout_s:.0f} s"
                else:
                    status.level, status.message = DiagnosticStatus.OK, "starting"
                status.values = [KeyValue(key="up", value=str(self.up[rid]))]
                array.status.append(status)
        return array


def nice_prefix(nice: int) -> str:
    """The launch-prefix running a node at niceness ``nice`` ('' for 0), its scheduler group
    included (``nodes/nice_group``: with autogroup scheduling ``nice`` alone does not lower a
    roslaunch node's share); ``nice -n`` if the helper cannot be found."""
    if not nice:
        return ""
    helper = Path(__file__).resolve().parents[3] / "nodes" / "nice_group"
    if not helper.is_file():
        import roslib.packages
        found = roslib.packages.find_resource("ommp_ros1", "nice_group")
        helper = Path(found[0]) if found else None
    return f"{helper} {int(nice)}" if helper is not None else f"nice -n {int(nice)}"


def _default_launch() -> str:
    here = Path(__file__).resolve().parents[3] / "launch" / "robot.launch"
    if here.is_file():
        return str(here)
    import rospkg
    return os.path.join(rospkg.RosPack().get_path("ommp_ros1"), "launch", "robot.launch")


def _watch_states(watch: FleetWatch, ids: Sequence[str]) -> dict:
    """A subscriber per robot's state until its first message: the spawner only needs to know the
    robot is up (receiving every robot's 20 Hz states kept 1.3 % of a core busy at 4 robots)."""
    from ommp_ros1.msg import RobotState
    subs: dict = {}

    def seen(_msg, rid: str) -> None:
        watch.saw_state(rid)
        sub = subs.get(rid)  # absent only if the first message beat the assignment below
        if sub is not None:
            sub.unregister()

    for rid in ids:
        subs[rid] = rospy.Subscriber(f"{rid}/state", RobotState, seen, rid, queue_size=1)
    return subs


def _check_started(parent, watch: "FleetWatch") -> None:
    """Report the robots' nodes that roslaunch could not start (no executable, bad args)."""
    active = {name.rsplit("-", 1)[0] for name in parent.pm.get_active_names()}
    for node in parent.config.nodes:
        full = (node.namespace + node.name).strip("/")
        if full not in active:
            node_name = full.rsplit("/", 1)[-1]
            watch.process_died(full + "-0", f"{node_name} was not started: roslaunch cannot find or run "
                                            f"{node.package}/{node.type} (see the launch log)")


def precompile(config_path: str, radius: float) -> float:
    """Fill the local planners' jit cache for the robots' configuration; returns the time [s].

    The configuration is robot.launch's: the YAML with the fleet's robot radius.
    """
    import time

    import numpy as np

    from ..config import from_dict, load_yaml
    from ..gridmap import GridMap
    from ..local_planner import LocalPlanner, LocalPlannerConfig
    data = load_yaml(config_path) or {}
    data.setdefault("model", {})["robot_radius_m"] = radius
    config = from_dict(LocalPlannerConfig, data, config_path)
    start = time.perf_counter()
    # A tiny map: the compiled code depends on having map constraints, not on the map.
    tiny = GridMap(np.zeros((4, 4), dtype=np.int8), 1.0, source="<fleet_spawner precompile>")
    LocalPlanner(config, tiny, "fleet_spawner").prepare()
    return time.perf_counter() - start


def _map_file() -> str:
    """The fleet's map file (from ~map or the shipped ~scenario), or '' (then the map topic)."""
    path = rospy.get_param("~map", "") or ""
    name = rospy.get_param("~scenario", "") or ""
    return path or (str(shipped_paths(name)[0]) if name else "")


def fake_fleet_xml(robots: Sequence[RobotSpec], namespace: str, extra: Mapping[str, Any], config: str) -> str:
    """Launch XML of the ``fake_fleet`` node serving every robot's channel of the loopback bus."""
    entries = [{"id": r.id, "channel": can_channel(namespace, r.id), "x": float(r.start.x),
                "y": float(r.start.y), "yaw": float(r.start.yaw)} for r in robots]
    bus = client_params(int(extra.get("can_port", DEFAULT_PORT)))
    return node_xml(namespace, "ommp_ros1", "fake_fleet", "fake_fleet",
                    {"fake_base/model": extra.get("model", "scout_mini")}, rosparam_files={"fake_base": config}, rosparams={"robots": entries, "bus": bus})


def _fleet_nodes(robots, radius: float, namespace: str, extra: Mapping[str, Any],
                 nice_prefix: str = "") -> List[str]:
    """The loopback bus, the fleet's fake bases, the global planner and rosbag record (run with
    ``nice_prefix``), as launch XML, when asked for."""
    out = []
    port = int(rospy.get_param("~can_port", 0))
    if port:  # started first, so the spawner stops it last: drivers shut down on a live bus
        out.append(node_xml(namespace, "ommp_ros1", "can_bus", "can_bus", {"port": port}))
    if extra.get("sim") and not extra.get("fake_base", True):
        config = extra.get("fake_base_config") or str(Path(_default_launch()).parents[1] / "config"
                                                      / "fake_base.yaml")
        out.append(fake_fleet_xml(robots, namespace, extra, config))
    if rospy.get_param("~global_planner", True):
        config = rospy.get_param("~planner_config", "") or str(Path(_default_launch()).parents[1]
                                                               / "config" / "global_planner.yaml")
        params = {"map": _map_file(), "robots": subset_file(robots, radius, namespace)}
        out.append(node_xml(namespace, "ommp_ros1", "global_planner", "global_planner", params,
                            rosparam_files={"planner": config}))
    bag = rospy.get_param("~record", "") or ""
    if bag:
        out.append(node_xml(namespace, "rosbag", "record", "record", {},
                            record_args(bag, [r.id for r in robots], namespace),
                            prefix=nice_prefix))
        rospy.loginfo("fleet_spawner: recording the fleet's topics to %s", bag)
    return out


def main() -> None:
    """Run the node."""
    rospy.init_node("fleet_spawner")
    logbridge.attach()
    try:
        robots, radius = fleet_robots()
    except ScenarioError as err:
        logbridge.fatal("fleet_spawner: %s", err)
    launch_file = rospy.get_param("~robot_launch", "") or _default_launch()
    extra = dict(rospy.get_param("~robot_args", {}) or {})
    if extra.get("sim") and rospy.get_param("~fake_fleet", True) and rospy.get_param("~spawn_robots", True):
        extra.setdefault("fake_base", False)  # the fleet's bases in one fake_fleet process
    prefix = nice_prefix(int(rospy.get_param("~sim_nice", 10)) if extra.get("sim") else 0)
    if prefix:
        extra.setdefault("planner_prefix", prefix)
    timeout_s = float(rospy.get_param("~startup_timeout_s", 60.0))
    namespace = rospy.get_namespace()
    ids = [r.id for r in robots]
    watch = FleetWatch(ids, namespace)
    xml = _launch_xml(robots, radius, namespace, launch_file, extra, prefix)
    if rospy.get_param("~precompile", True) and extra.get("local_planner", True):
        _prepare_planners(extra, launch_file, radius)
        if rospy.is_shutdown():
            return
    uuid = roslaunch.rlutil.get_or_generate_uuid(None, False)
    roslaunch.configure_logging(uuid)
    # Short stop timeouts, so the fleet launch's own SIGINT timeout (15 s) is never reached.
    parent = roslaunch.parent.ROSLaunchParent(uuid, [], roslaunch_strs=xml, process_listeners=[watch],
                                              show_summary=False, sigint_timeout=5.0, sigterm_timeout=2.0)
    subs = _watch_states(watch, ids)
    diag = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=5)
    loading = io.StringIO()
    with contextlib.redirect_stdout(loading):  # the loader prints every parameter it adds
        parent.start(auto_terminate=False)
    _check_started(parent, watch)
    rospy.loginfo("fleet_spawner: started %d robots (%s) in %s from %s", len(ids), ", ".join(ids),
                  namespace, launch_file)
    _supervise(parent, watch, ids, timeout_s, diag)
    parent.shutdown()
    rospy.signal_shutdown("fleet stopped")
    del subs


def _launch_xml(robots, radius: float, namespace: str, launch_file: str, extra: dict, prefix: str) -> List[str]:
    """The fleet's own nodes and, unless ``~spawn_robots`` is false (a lab host: each robot runs
    robot.launch on its own computer), one robot.launch per robot."""
    spawn = rospy.get_param("~spawn_robots", True)
    xml = [robot_launch_xml(r, namespace, launch_file,
                            {"sim_channel": can_channel(namespace, r.id), "robot_radius": radius,
                             **extra}) for r in robots] if spawn else []
    return _fleet_nodes(robots, radius, namespace, extra, prefix) + xml


def _prepare_planners(extra: dict, launch_file: str, radius: float) -> None:
    """Build (or load from the cache) the local planners' NLP once, before the robots start."""
    config_path = extra.get("local_planner_config") or str(Path(launch_file).parents[1] / "config"
                                                           / "local_planner.yaml")
    rospy.loginfo("fleet_spawner: preparing the local planners' NLP (%s; compiled once, cached)", config_path)
    try:
        rospy.loginfo("fleet_spawner: local planners ready in %.1f s", precompile(config_path, radius))
    except OmmpError as err:
        rospy.logerr("fleet_spawner: cannot prepare the local planners (%s); each robot will try", err)


def _supervise(parent, watch: "FleetWatch", ids: List[str], timeout_s: float, diag) -> None:
    """Publish the fleet's diagnostics on ``diag`` every second and name each robot that did not
    come up within ``timeout_s``, until roslaunch's process monitor has stopped the robots (it
    takes over SIGINT/SIGTERM; when it is done its thread ends, and so does this loop)."""
    start = rospy.get_time()
    reported = set()
    rate = rospy.Rate(1.0)
    while not rospy.is_shutdown() and parent.pm.is_alive():
        waited = rospy.get_time() - start
        diag.publish(watch.diagnostics(rospy.Time.now(), waited, timeout_s))
        for rid in ids:
            if waited > timeout_s and not watch.up[rid] and rid not in reported:
                reported.add(rid)
                rospy.logerr("fleet_spawner: robot %s did not come up: no %s within %.0f s%s", rid,
                             rospy.resolve_name(f"{rid}/state"), timeout_s,
                             f" ({'; '.join(watch.dead[rid])})" if watch.dead[rid] else "")
        parent.spin_once()  # roslaunch jobs that must run on the main thread
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break
