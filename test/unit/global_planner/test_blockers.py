"""Robots that will not move: which they are, and that the others' replans close them."""
from __future__ import annotations

import logging

import numpy as np
import pytest

from ommp_ros1.global_planner.blockers import Blocker, BlockerTracker

from .conftest import RADIUS_FREE, disc_clear, planned_fleet

# a runs by the lower gap beside the island; c (upper side) dies in that gap
ROBOTS = [("a", (1.0, 2.6, 0.0), (9.0, 2.6, 0.0)), ("c", (1.0, 5.0, 0.0), (9.0, 5.0, 0.0))]
GAP = (5.0, 1.0)


def test_tracker_unresponsive_at_odometry_and_stopped_for_long():
    t = BlockerTracker(state_timeout_s=0.5, blocked_after_s=3.0)
    for rid, xy in (("a", (1.0, 1.0)), ("b", (2.0, 2.0)), ("c", (3.0, 3.0))):
        t.observe_state(rid, xy, "moving", -1.0)
    t.observe_state("a", (1.0, 1.0), "moving", 0.0)
    t.observe_state("b", (2.0, 2.0), "stopped", 0.0)
    t.observe_state("c", (3.0, 3.0), "arrived", 0.0)
    t.observe_odometry("a", (1.2, 1.0))
    for now in np.arange(0.1, 3.0, 0.1):  # b and c keep publishing, a has stopped
        t.observe_state("b", (2.0, 2.0), "stopped", now)
        t.observe_state("c", (3.0, 3.0), "arrived", now)
    assert [(b.robot, b.xy, b.reason) for b in t.unresponsive(2.95)] == [("a", (1.2, 1.0), "unresponsive")]
    assert [b.robot for b in t.blockers(2.95)] == ["a"]  # b stopped 2.9 s: not yet
    t.observe_state("b", (2.0, 2.0), "stopped", 3.0)
    t.observe_state("c", (3.0, 3.0), "arrived", 3.0)
    assert [(b.robot, b.reason) for b in t.blockers(3.0)] == [("a", "unresponsive"), ("b", "stopped")]
    t.observe_state("b", (2.0, 2.0), "moving", 3.1)  # it moves again: no longer a blocker
    t.observe_state("b", (2.0, 2.0), "stopped", 3.2)  # and a new stop starts its clock again
    assert [b.robot for b in t.blockers(3.3)] == ["a"]


def test_tracker_a_robot_that_never_moved_is_starting_up_not_blocking():
    t = BlockerTracker(state_timeout_s=0.5, blocked_after_s=3.0)
    for now in np.arange(0.0, 60.0, 0.1):  # preparing its NLP: STOPPED for a minute
        t.observe_state("d", (4.0, 4.0), "stopped", now)
        t.observe_state("e", (5.0, 5.0), "idle", now)
    assert t.blockers(60.0) == []
    assert [b.robot for b in t.unresponsive(70.0)] == ["d", "e"]  # still published for the local planners
    assert t.blockers(70.0) == []
    t.observe_state("d", (4.0, 4.0), "moving", 71.0)
    t.observe_state("d", (4.5, 4.0), "failed", 72.0)
    assert [(b.robot, b.xy) for b in t.blockers(75.0)] == [("d", (4.5, 4.0))]


def test_tracker_a_robot_never_heard_from_is_a_still_disc_at_its_start_not_a_blocker():
    t = BlockerTracker(state_timeout_s=0.5, blocked_after_s=3.0)
    t.expect("f", (6.0, 1.0), 0.0)
    t.expect("g", (7.0, 1.0), 0.0)
    assert t.unresponsive(0.4) == []  # the node has just started: give them the timeout
    t.observe_state("g", (7.1, 1.0), "stopped", 0.45)
    t.expect("g", (7.0, 1.0), 0.5)  # expecting again never overrides what a robot said
    t.observe_odometry("f", (6.2, 1.0))
    assert [(b.robot, b.xy, b.reason) for b in t.unresponsive(0.9)] == [("f", (6.2, 1.0), "unresponsive")]
    assert t.blockers(60.0) == []  # never moved: the others are not rerouted round its start
    assert t.status("f") == "unheard"
    t.observe_state("f", (6.2, 1.0), "idle", 61.0)  # its planner came up at last
    assert "f" not in [b.robot for b in t.unresponsive(61.2)]


@pytest.fixture
def fleet():
    with planned_fleet(ROBOTS) as service:
        yield service


def _gap(path, xy=GAP):
    return float(np.hypot(*(path.xy - np.asarray(xy)).T).min())


def test_a_path_through_a_new_blocker_is_replanned_without_a_request(fleet):
    old = fleet.path("a")
    assert _gap(old) < 0.7  # a's path runs through the gap where c stops
    fleet.update_state("a", *old.xy[20], 1.0)
    sent = fleet.set_blockers([Blocker("c", GAP, "unresponsive", 0.0)])
    assert sent == ["a"]  # c itself is not replanned
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.robot == "a" and out.kind == "replan" and out.error is None and not out.rejected
    assert out.choice is None and "runs through c (unresponsive)" in out.reason
    assert out.revision == 2 and np.allclose(out.path.xy[0], old.xy[20])
    assert _gap(out.path) >= 2 * 0.35  # a closed disc, not only a penalty
    assert disc_clear(fleet.planner.map, out.path.xy, RADIUS_FREE) >= RADIUS_FREE
    # the same blocker again changes nothing
    assert fleet.set_blockers([Blocker("c", GAP, "unresponsive", 0.0)]) == []
    assert fleet.wait_idle() and fleet.revision("a") == 2


def test_a_replan_request_without_regions_still_closes_the_blocker(fleet):
    # what the local planner sends: the unresponsive robot is not among its regions
    fleet.set_blockers([Blocker("c", (9.0, 5.0), "stopped", 0.0)])  # on nobody's way
    assert fleet.wait_idle() and fleet.revision("a") == 1
    fleet.set_blockers([Blocker("c", GAP, "stopped", 0.0)])  # it moved (was towed) into the gap
    assert fleet.wait_idle() and fleet.revision("a") == 2
    before = fleet.path("a")
    fleet.replan("a", tuple(before.xy[10]), np.empty((0, 2)), None)
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.error is None and _gap(out.path if not out.rejected else before) >= 0.7


def test_a_robot_standing_close_to_the_blocker_can_still_leave(fleet):
    old = fleet.path("a")
    k = int(np.argmin(np.abs(np.hypot(*(old.xy - GAP).T) - 0.62)))  # 0.62 m before c, on its path
    fleet.update_state("a", *old.xy[k], 1.0)
    fleet.set_blockers([Blocker("c", GAP, "unresponsive", 0.0)])
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.error is None and out.revision == 2
    gap = np.hypot(*(out.path.xy - GAP).T)
    assert gap.min() >= 0.6 and gap[out.path.s > 0.3].min() >= 0.75  # backs away, never slips past


def test_a_new_goal_goes_round_a_blocker(fleet):
    fleet.set_blockers([Blocker("a", (5.0, 4.9), "failed", 0.0)])  # a dies in the upper gap
    assert fleet.wait_idle()
    fleet.update_state("c", 1.0, 5.0, 1.0)
    fleet.set_goal("c", (9.0, 4.5))
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.robot == "c" and out.kind == "plan" and out.error is None
    assert _gap(out.path, (5.0, 4.9)) >= 0.7


def test_unknown_and_off_map_blockers_are_logged_and_change_nothing(fleet, caplog):
    with caplog.at_level(logging.WARNING, logger="ommp_ros1.global_planner.fleet"):
        sent = fleet.set_blockers([Blocker("zz", GAP, "unresponsive", 0.0),
                                   Blocker("c", (50.0, -3.0), "unresponsive", 0.0),
                                   Blocker("c", (float("nan"), 1.0), "unresponsive", 0.0)])
        fleet.set_blockers([Blocker("zz", GAP, "unresponsive", 0.0)])  # logged once, not every tick
    assert sent == [] and fleet.blockers() == {}
    assert fleet.wait_idle() and fleet.revision("a") == 1 and fleet.revision("c") == 1
    text = [r.getMessage() for r in caplog.records]
    assert sum("blocker 'zz' is not a robot of this fleet (a, c)" in m for m in text) == 1
    assert any("robot c: blocked at (50.00, -3.00) m, cell (" in m and "outside the map island" in m
               for m in text)
    assert any("robot c: blocked at a non-finite position" in m for m in text)
    # a usable blocker afterwards works as usual
    assert fleet.set_blockers([Blocker("c", GAP, "unresponsive", 0.0)]) == ["a"]
    assert fleet.wait_idle()


def test_paths_through_a_blocker_are_replanned_once_it_has_held(fleet):
    old = fleet.path("a")
    fleet.update_state("a", *old.xy[20], 1.0)
    c = Blocker("c", GAP, "unresponsive", 10.0)  # its last state came at 10 s
    assert fleet.set_blockers([c], now_s=10.6) == []  # a pause, perhaps: not yet
    assert fleet.blockers() == {"c": GAP}  # but a replan asked for now closes it already
    fleet.replan("a", tuple(old.xy[20]), np.empty((0, 2)), None)
    assert fleet.wait_idle()
    assert fleet.outcomes[-1].reason and _gap(fleet.path("a")) >= 0.7
    fleet.set_blockers([], now_s=11.0)  # it came back; dies again later
    fleet.update_state("a", *old.xy[20], 12.0)
    fleet.set_goal("a", (9.0, 2.6))  # the old way, through the gap
    assert fleet.wait_idle() and _gap(fleet.path("a")) < 0.7
    c = Blocker("c", GAP, "unresponsive", 20.0)
    assert fleet.set_blockers([c], now_s=21.0) == []
    assert fleet.set_blockers([c], now_s=23.1) == ["a"]  # held 3 s (replan.blocked_after_s)
    assert fleet.set_blockers([c], now_s=23.2) == []  # once
    assert fleet.wait_idle() and _gap(fleet.path("a")) >= 0.7


def test_tracker_forgotten_odometry_falls_back_to_the_last_state():
    t = BlockerTracker(state_timeout_s=0.5, blocked_after_s=3.0)
    t.observe_state("a", (1.0, 1.0), "moving", 0.0)
    t.observe_odometry("a", (1.2, 1.0))
    assert [b.xy for b in t.unresponsive(1.0)] == [(1.2, 1.0)]
    t.forget_odometry("a")  # its state came back, then went silent again before new odometry
    assert [b.xy for b in t.unresponsive(1.0)] == [(1.0, 1.0)]
