"""``local_planner``: one per robot, in the robot's namespace (msg/TOPICS.md).

Parameters (private):
    ~local_planner (dict): :class:`LocalPlannerConfig` (``config/local_planner.yaml``).
    ~initial_pose ([x, y, yaw], [0, 0, 0]): the static map -> <id>/odom transform.
    ~robot_id (str, default: the namespace's last part).
    ~frame_id (str, "map"): frame of the published trajectory and state.
    ~odom_timeout (float, 0.5 s) and ~path_timeout (float, 5 s; 0 = never): older
        odometry, or no word from the global planner for this long (neither a path nor
        this robot's neighbour set, which it publishes at 10 Hz) -> controlled stop,
        state STOPPED with the reason.
    ~replan_cooldown (float, 2 s): while the replan flag stays up, a new request at
        most this often (the first goes out when it rises or the path changed).
    ~wait_for_map (bool, true): no solve before ``../map`` has arrived and its NLP is
        ready (false: plan in open space until a map comes, as the rostest without one).
Subscribes: ``odom`` (nav_msgs/Odometry), ``weighted_path`` (WeightedPath),
    ``neighbours`` (NeighbourSet), for each neighbour ``../<id>/local_trajectory``
    (LocalTrajectory), ``../<id>/weighted_path`` and ``../<id>/state`` (RobotState),
    ``../map`` (OccupancyGrid, latched), ``../moving_obstacles`` and
    ``../unresponsive_robots`` (MovingObstacleArray, the global planner's robots
    whose planner died).
Priority beyond the paper: a neighbour that is not on a solved plan (its state is
    STOPPED or FAILED, or older than ~odom_timeout) outranks this robot whatever
    the weights, on its last trajectory, or still at its state's pose if it
    stopped publishing trajectories; an unresponsive robot is a still obstacle, and so is
    a neighbour that publishes a state but no trajectory yet (its planner is preparing).
Publishes: ``local_trajectory`` (LocalTrajectory, 20 Hz, with the solve's figures: status,
    solver, NLP wall and CPU time, and the period's: ``cycle_time`` from the period's
    scheduled start to publication, ``missed_periods`` without a solve; see PeriodClock),
    ``state`` (RobotState, 20 Hz, and at least every 0.1 s while a solve runs long; while it is
    overdue, with a trajectory of status OVERDUE: the last plan slowed, see controller),
    ``replan_request`` (ReplanRequest, when the trigger rises), ``wheel_cmd``
    (WheelCommand, 200 Hz, once the first map's NLP is ready; see start). A bad
    configuration ends the node with a fatal log and exit status 1; a bad input message
    is logged (throttled) and the robot stops.
A received map is prepared (its NLP built or loaded) before it is used; until then,
or for good if it cannot be, the robot is in a controlled stop saying why (before the
first map's, with no solve and no wheel command: the driver's watchdog holds the base).
"""
from __future__ import annotations

import threading
import time
import warnings
from dataclasses import replace
from typing import Dict, Optional

import numpy as np
import rospy
from geometry_msgs.msg import Point, Pose2D as Pose2DMsg
from nav_msgs.msg import OccupancyGrid, Odometry
from ommp_ros1.msg import (LocalTrajectory, MovingObstacleArray, NeighbourSet, ReplanRequest, RobotState,
                           WeightedPath, WheelCommand)

from ..config import from_dict
from ..errors import OmmpError
from ..local_planner import (LocalPlanner, LocalPlannerConfig, WheelCommandSource, avoid_points, outranks,
                             solve_state)
from . import logbridge
from .conversions import msg_to_grid
from .local_planner_conv import (moving_obstacles, names, neighbour_obstacle, odom_to_state, path_ahead,
                                 path_arrays, path_to_reference, plan_to_msg, state_only_obstacle)
from .period_clock import PeriodClock


_GOAL_TOL_M = 0.1  # ARRIVED: this close to the path's end [m], and at rest


def _synchronous_publisher(topic: str, kind) -> rospy.Publisher:
    """A publisher that writes in the caller's thread (rospy's queue_size=None).

    A queued rospy publisher hands every message to a writer thread and then
    yields the GIL (``time.sleep(0)``); at 200 Hz on a loaded machine that hand-off
    was a fifth of this node's busy time and delayed the command timer. The wheel
    commands go to one driver on the same machine, so writing them directly is safe.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)  # rospy's nudge towards queue_size
        return rospy.Publisher(topic, kind, queue_size=None)


class LocalPlannerNode:
    """Wiring of one robot's LocalPlanner (see module doc)."""

    HEARTBEAT_S = 0.1  # a state at least this often, solved or not [s]

    def __init__(self, config: LocalPlannerConfig) -> None:
        self.config = config
        self.robot_id = str(rospy.get_param("~robot_id", rospy.get_namespace().strip("/").split("/")[-1] or "robot"))
        self.initial = tuple(float(v) for v in rospy.get_param("~initial_pose", [0.0, 0.0, 0.0]))
        self.frame_id = str(rospy.get_param("~frame_id", "map"))
        self.odom_timeout = float(rospy.get_param("~odom_timeout", 0.5))
        self.path_timeout = float(rospy.get_param("~path_timeout", 5.0))
        self.replan_cooldown = float(rospy.get_param("~replan_cooldown", 2.0))
        self.parent = rospy.get_namespace().rstrip("/").rsplit("/", 1)[0] + "/"
        self.lock = threading.Lock()
        self.state: Optional[np.ndarray] = None
        self.odom_time = self.odom_stamp = -1.0
        self.global_heard_at = -1.0  # the global planner's last path or neighbour set [s]
        self.path: Optional[WeightedPath] = None
        self.reference = None
        self.trajectories: Dict[str, LocalTrajectory] = {}
        self.paths: Dict[str, tuple] = {}  # rid -> path_arrays of its weighted_path
        self.lane_paths: Dict[str, tuple] = {}  # rid -> (path_arrays, Lanes, the line it tracks): _lane_of
        self.states: Dict[str, tuple] = {}  # rid -> (receipt time [s], RobotState)
        self.unresponsive: list = []
        self.subs: Dict[str, list] = {}
        self.obstacles: list = []
        self.planner = LocalPlanner(config, None, self.robot_id)
        self.source = WheelCommandSource(config, realtime=True)
        self.stopped_reason = ""
        # Why there is no planner for the map yet ('' = none pending). A robot that solved before
        # its map arrived ignored the walls and compiled the map-less NLP in its timer, which
        # froze the node for a minute while its neighbours could not hear it.
        self.map_pending = f"waiting for {self.parent}map" if rospy.get_param("~wait_for_map", True) else ""
        self.control_started = False  # the solve timer and the command loop run (see start)
        self.stopping = threading.Event()  # ends the command loop (shutdown)
        self.cmd_thread: Optional[threading.Thread] = None
        self.replan_sent = (-1, -float("inf"))  # (path revision, time [s]) of the last request
        self.last_state: Optional[RobotState] = None
        self.last_state_at = -float("inf")  # time.monotonic() of its publication
        self.last_traj_at = -float("inf")  # time.monotonic() of the last local_trajectory
        self.clock = PeriodClock(1.0 / config.horizon.solve_hz)
        self.last_due: Optional[float] = None  # the previous solve period's scheduled start [s]
        self.pub_traj = rospy.Publisher("local_trajectory", LocalTrajectory, queue_size=1)
        self.pub_state = rospy.Publisher("state", RobotState, queue_size=1)
        self.pub_replan = rospy.Publisher("replan_request", ReplanRequest, queue_size=1)
        self.pub_cmd = _synchronous_publisher("wheel_cmd", WheelCommand)
        rospy.Subscriber("odom", Odometry, self.on_odom, queue_size=1)
        rospy.Subscriber("weighted_path", WeightedPath, self.on_path, queue_size=1)
        rospy.Subscriber("neighbours", NeighbourSet, self.on_neighbours, queue_size=1)
        rospy.Subscriber(self.parent + "map", OccupancyGrid, self.on_map, queue_size=1)
        rospy.Subscriber(self.parent + "moving_obstacles", MovingObstacleArray, self.on_moving, queue_size=1)
        rospy.Subscriber(self.parent + "unresponsive_robots", MovingObstacleArray, self.on_unresponsive,
                         queue_size=1)

    # ---- inputs -------------------------------------------------------------------
    def on_odom(self, msg: Odometry) -> None:
        state = odom_to_state(msg, self.initial, self.config.model.axle_track_m)
        with self.lock:
            self.state, self.odom_time = state, rospy.get_time()
            self.odom_stamp = msg.header.stamp.to_sec() or self.odom_time

    def on_path(self, msg: WeightedPath) -> None:
        with self.lock:
            if self.path is not None and msg.revision == self.path.revision and msg.robot_id == self.path.robot_id:
                # the same path again (a re-broadcast, a reconnection): keep the reference, whose
                # identity tells the planner it is the same path (goal line memory, late answers)
                self.path, self.global_heard_at = msg, rospy.get_time()
                return
        try:
            reference = path_to_reference(msg)
        except OmmpError as err:
            rospy.logwarn_throttle(5.0, "local_planner %s: %s", self.robot_id, err)
            return
        with self.lock:
            if self.path is None or msg.revision != self.path.revision:
                self.planner.trigger.reset(rospy.get_time())
            self.path, self.reference, self.global_heard_at = msg, reference, rospy.get_time()

    def on_map(self, msg: OccupancyGrid) -> None:
        # Until the map's planner is ready the robot stays stopped: solving on without the
        # map would ignore its walls, and compile the map-less NLP (minutes) in the timer.
        with self.lock:
            self.map_pending = "preparing the local NLP for the map"
        try:
            grid = msg_to_grid(msg, f"{self.parent}map")
            planner = LocalPlanner(self.config, grid, self.robot_id)
            planner.prepare()  # builds (or loads compiled) solvers before it is swapped in
        except OmmpError as err:
            rospy.logerr("local_planner %s: %smap unusable: %s", self.robot_id, self.parent, err)
            with self.lock:
                self.map_pending = f"{self.parent}map unusable: {err}"
            return
        with self.lock:
            planner.previous, planner.last_solved = self.planner.previous, self.planner.last_solved
            self.planner, self.map_pending = planner, ""
        self.start_control()

    def on_moving(self, msg: MovingObstacleArray) -> None:
        try:
            obstacles = moving_obstacles(msg)
        except OmmpError as err:
            rospy.logwarn_throttle(5.0, "local_planner %s: moving_obstacles: %s", self.robot_id, err)
            return
        with self.lock:
            self.obstacles = obstacles

    def on_unresponsive(self, msg: MovingObstacleArray) -> None:
        try:
            robots = [o for o in moving_obstacles(msg) if o.id != self.robot_id]
        except OmmpError as err:
            rospy.logwarn_throttle(5.0, "local_planner %s: unresponsive_robots: %s", self.robot_id, err)
            return
        with self.lock:
            self.unresponsive = robots

    def _on_state(self, msg: RobotState, rid: str) -> None:
        with self.lock:
            if rid in self.subs:
                self.states[rid] = (rospy.get_time(), msg)

    def on_neighbours(self, msg: NeighbourSet) -> None:
        with self.lock:
            if self.path is not None:  # the global planner is alive and our path still stands
                self.global_heard_at = rospy.get_time()
        wanted = set(names(msg.neighbours)) - {self.robot_id}
        for rid in set(self.subs) - wanted:
            for sub in self.subs.pop(rid):
                sub.unregister()
            with self.lock:
                self.trajectories.pop(rid, None)
                self.paths.pop(rid, None)
                self.lane_paths.pop(rid, None)
                self.states.pop(rid, None)
            self.planner.priority.forget(rid)
        for rid in wanted - set(self.subs):
            self.subs[rid] = [
                rospy.Subscriber(f"{self.parent}{rid}/local_trajectory", LocalTrajectory,
                                 self._store, (self.trajectories, rid), queue_size=1),
                rospy.Subscriber(f"{self.parent}{rid}/weighted_path", WeightedPath,
                                 self._on_neighbour_path, rid, queue_size=1),
                rospy.Subscriber(f"{self.parent}{rid}/state", RobotState, self._on_state, rid, queue_size=1)]

    def _on_neighbour_path(self, msg: WeightedPath, rid: str) -> None:
        arrays = path_arrays(msg)
        with self.lock:
            if rid in self.subs:
                self.paths[rid] = arrays

    def _lane_of(self, rid: str) -> tuple:
        """A neighbour's path as the line it tracks (``lanes``), as ``path_arrays``; converted once
        per path and map (call with the lock held)."""
        path, lanes = self.paths[rid], self.planner.lanes
        known = self.lane_paths.get(rid)
        if known is None or known[0] is not path or known[1] is not lanes:
            try:
                line = lanes.points(path[0])
            except OmmpError as err:  # its non-finite points are the trigger's problem, not ours
                rospy.logwarn_throttle(5.0, "local_planner %s: %s's path: %s", self.robot_id, rid, err)
                line = path[0]
            known = (path, lanes, (line, path[1]))
            self.lane_paths[rid] = known
        return known[2]

    def _store(self, msg, where) -> None:
        table, rid = where
        with self.lock:
            if rid in self.subs:
                table[rid] = msg

    # ---- timers -------------------------------------------------------------------
    def stale(self, now: float) -> str:
        """Why the inputs cannot be trusted now ('' if they can)."""
        if self.map_pending:
            return self.map_pending
        if self.state is None or now - self.odom_time > self.odom_timeout:
            return f"odometry stale (none for {self.odom_timeout:.2f} s)"
        if self.reference is None:
            return "no global path yet"
        if self.path_timeout > 0 and now - self.global_heard_at > self.path_timeout:
            return f"global planner silent (no path or neighbour set for {self.path_timeout:.1f} s)"
        return ""

    def solve(self, _event=None) -> None:
        due = self.clock.start(time.monotonic())
        late_s, self.last_due = self.clock.late_s(self.last_due, due), due
        now = rospy.get_time()
        with self.lock:
            reason = self.stale(now)
            state, reference, planner, path = self.state, self.reference, self.planner, self.path
            age = now - self.odom_stamp
            reach = 2 * self.config.limits.wheel_speed_mps * self.config.horizon.step_s * \
                self.config.horizon.matching_points
            gone = {o.id for o in self.unresponsive}
            neighbours = []
            for rid, traj in self.trajectories.items():
                if rid in gone:  # its last trajectory is where it meant to go, not where it stopped
                    continue
                ahead = path_ahead(self._lane_of(rid), traj.weight, reach) if rid in self.paths else None
                neighbours.append((traj, ahead, self.states.get(rid)))
            silent = [(rid, st) for rid, st in self.states.items()
                      if rid not in gone and not getattr(self.trajectories.get(rid), "points", None)]
            obstacles = list(self.obstacles) + list(self.unresponsive)
        if reason:
            self.stop(now, reason, state)
            return
        try:
            others = [neighbour_obstacle(t, a, st, now, self.odom_timeout) for t, a, st in neighbours if t.points]
            others += [state_only_obstacle(rid, st, now, self.config.model.robot_radius_m) for rid, st in silent]
            start = solve_state(state, age, self.source.current(), self.config)
            planner.trigger.pause(now, late_s)  # a stall of its own making is no reason to replan
            plan = planner.step(now, start, reference, others, obstacles)
        except OmmpError as err:
            self.stop(now, str(err), state)
            rospy.logwarn_throttle(2.0, "local_planner %s: %s", self.robot_id, err)
            return
        self.stopped_reason = ""
        self.source.set_plan(plan, rospy.get_time())
        slowed = self._slowed() if self.source.plan is not plan else None
        if slowed is not None:  # a fallback while the last plan is overdue: the robot slows along that
            plan = replace(plan, times=slowed.times, states=slowed.states, controls=slowed.controls,
                           reason=f"{plan.reason}; {slowed.reason}" if plan.reason else slowed.reason)
        msg = plan_to_msg(plan, self.robot_id, self.config.model.robot_radius_m, self.frame_id)
        msg.period, msg.missed_periods = self.clock.period, self.clock.take_missed()
        msg.cycle_time = time.monotonic() - due  # the plan is out now: what its neighbours wait for
        self._send_traj(msg)
        self.publish_state(state, plan.weight, plan.replan, self.status_of(plan, state, reference), plan.reason)
        if plan.replan and path is not None and self._may_ask(path.revision, now):
            self.replan_sent = (path.revision, now)
            self.request_replan(state, plan.weight, others)

    def _may_ask(self, revision: int, now: float) -> bool:
        """A new path is asked for once per path revision, then again every ~replan_cooldown s.

        Once per revision only, a robot whose first request was rejected (the new
        path was not faster then) or failed never asked again, however long it queued.
        """
        last_revision, last_time = self.replan_sent
        return revision != last_revision or now - last_time >= self.replan_cooldown

    def status_of(self, plan, state, reference) -> int:
        at_goal = float(np.hypot(*(state[:2] - reference.end))) < _GOAL_TOL_M
        if at_goal and np.max(np.abs(state[2:4])) < 0.05:
            return RobotState.ARRIVED
        if plan.status != "solved":
            return RobotState.STOPPED
        return RobotState.WAITING if np.max(np.abs(plan.states[:, 2:4])) < 0.05 else RobotState.MOVING

    def stop(self, now: float, reason: str, state) -> None:
        if reason != self.stopped_reason:
            rospy.logwarn("local_planner %s: controlled stop: %s", self.robot_id, reason)
            self.source.stop(now, reason)
            self.stopped_reason = reason
        if state is not None:
            status = RobotState.IDLE if self.reference is None else RobotState.STOPPED
            self.publish_state(state, 0.0, False, status, reason)

    def publish_state(self, state, weight, replan, status, message) -> None:
        msg = RobotState(robot_id=self.robot_id, weight=float(weight), replan=bool(replan),
                         status=status, message=message)
        self._send_state(msg, state)

    def _send_state(self, msg: RobotState, state) -> None:
        with self.lock:  # the newest odometry: a long solve's start pose would be stale by now
            state = self.state if self.state is not None else state
            msg.header.stamp, msg.header.frame_id = rospy.Time.now(), self.frame_id
            msg.pose = Pose2DMsg(float(state[0]), float(state[1]), float(state[4]))
            msg.v_right, msg.v_left = float(state[2]), float(state[3])
            self.last_state, self.last_state_at = msg, time.monotonic()
        self.pub_state.publish(msg)

    def _send_traj(self, msg: LocalTrajectory) -> None:
        self.last_traj_at = time.monotonic()
        self.pub_traj.publish(msg)

    def _slowed(self):
        """What the robot does while its plan is overdue, from its newest odometry (None if it is not)."""
        now = rospy.get_time()
        with self.lock:
            state, age = self.state, now - self.odom_stamp
        if state is None or not self.source.overdue(now):
            return None
        return self.source.overdue_plan(now, solve_state(state, age, self.source.current(), self.config))

    def start(self) -> None:
        """The heartbeat now; solving and the 200 Hz commands once the map's NLP is ready.

        Preparing takes about 1 s of CPU. With the solve and command timers running beside it,
        each planner of an 8-robot demo got a few percent of a core, most of it spent on those
        timers, and 5 of 8 had not finished after 300 s. Until its planner is ready the robot sends
        no wheel commands: its driver's watchdog holds the base at zero speed, and the heartbeat
        publishes the state with the reason.
        """
        rospy.Timer(rospy.Duration(self.HEARTBEAT_S), self.heartbeat)
        if not self.map_pending:
            self.start_control()

    def start_control(self) -> None:
        with self.lock:
            if self.control_started:
                return
            self.control_started = True
        rospy.Timer(rospy.Duration(1.0 / self.config.horizon.solve_hz), self.solve)
        self.cmd_thread = threading.Thread(target=self._command_loop, name="wheel_cmd", daemon=True)
        self.cmd_thread.start()

    def shutdown(self) -> None:
        """End the command loop, then send zero speed once (the loop must not follow it)."""
        self.stopping.set()
        if self.cmd_thread is not None:
            self.cmd_thread.join(0.1)
        self.pub_cmd.publish(WheelCommand())

    def _command_loop(self) -> None:
        """The 200 Hz wheel commands on a monotonic grid.

        Not a rospy.Timer: its bookkeeping (rospy.Time arithmetic and a TimerEvent per call)
        doubled the loop's cost, and on a starved machine this loop takes most of what the
        planner process gets, leaving less to its solves.
        """
        period = 1.0 / self.config.horizon.control_hz
        tick = time.monotonic()
        while not self.stopping.is_set():
            tick += period
            delay = tick - time.monotonic()
            if delay > 0.0 and self.stopping.wait(delay):
                return
            if delay < -2.0 * period:  # starved or suspended: resume from now rather than burst
                tick = time.monotonic()
            try:
                self.command()
            except rospy.ROSException:  # the publisher closed: the node is shutting down
                return

    def heartbeat(self, _event=None) -> None:
        """Re-publish the last state at the odometry's pose when no solve has for a while; while
        the plan is overdue, also the trajectory the robot slows along (status OVERDUE).

        A solve can take several periods on a loaded machine, and a state silent for the
        global planner's ~state_timeout made this robot "unresponsive" to everyone: its
        neighbours then took it for a still disc and ignored the trajectory it drove.
        """
        with self.lock:
            last, at, state = self.last_state, self.last_state_at, self.state
            preparing = self.map_pending if not self.control_started else ""
        if preparing:
            self.stop(rospy.get_time(), preparing, state)
            return
        due = time.monotonic() - self.last_traj_at > self.HEARTBEAT_S
        slowed = self._slowed() if last is not None and due else None  # a forecast only when one is due
        if slowed is not None:
            msg = plan_to_msg(replace(slowed, weight=last.weight), self.robot_id,
                              self.config.model.robot_radius_m, self.frame_id)
            msg.period = self.clock.period
            self._send_traj(msg)
            self.publish_state(state, last.weight, last.replan, RobotState.STOPPED, slowed.reason)
            return
        if last is not None and state is not None and time.monotonic() - at > self.HEARTBEAT_S:
            msg = RobotState(robot_id=last.robot_id, weight=last.weight, replan=last.replan,
                             status=last.status, message=last.message)
            self._send_state(msg, state)

    def request_replan(self, state, weight: float, others) -> None:
        """Ask the global planner for a new path round the regions of the neighbours that
        outrank this robot (``avoid_points``, as the simulator asks).

        avoid_radius 0: the global planner's replan.region_radius_m, the radius the simulator's
        replans use (this node asked for d0 = 0.75 m against the simulator's 0.7 m until the
        eighth session, and for every neighbour's trajectory, lower ones too, until the
        nineteenth: the simulator avoids the higher ones only, trajectories and paths ahead).
        """
        tie = self.config.barrier.priority_hysteresis_m
        higher = [o for o in others if outranks(o.id, o.weight, self.robot_id, weight, tie)]
        avoid = avoid_points(state[:2], higher, self.config.barrier.radius_m)
        msg = ReplanRequest(robot_id=self.robot_id, blocking_robots=[o.id for o in higher], avoid_radius=0.0,
                            max_pace=float(self.planner.trigger.max_pace_mps or 0.0))
        msg.header.stamp, msg.header.frame_id = rospy.Time.now(), self.frame_id
        msg.pose = Pose2DMsg(float(state[0]), float(state[1]), float(state[4]))
        if avoid is not None:
            msg.avoid = [Point(float(x), float(y), 0.0) for x, y in avoid]
        self.pub_replan.publish(msg)

    def command(self) -> None:
        v_r, v_l = self.source.command(rospy.get_time())
        msg = WheelCommand(v_right=v_r, v_left=v_l)
        msg.header.stamp = rospy.Time.now()
        self.pub_cmd.publish(msg)


def main() -> None:
    """Run the node."""
    rospy.init_node("local_planner")
    logbridge.attach()
    try:
        config = from_dict(LocalPlannerConfig, rospy.get_param("~local_planner", {}), "~local_planner")
        node = LocalPlannerNode(config)
    except OmmpError as err:
        logbridge.fatal("local_planner: %s", err)
    node.start()
    rospy.on_shutdown(node.shutdown)
    rospy.spin()
