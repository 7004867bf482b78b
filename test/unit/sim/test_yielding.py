"""The yielding rule's decisions on the single lane: order, who obstructs, refuges, hand-over, release.

Every test places robots by hand and calls the rule directly (no local planner
runs), so the outcomes do not depend on solve times.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.local_planner import braking_plan
from ommp_ros1.scenario import load_named
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.refuge import remaining_way
from ommp_ros1.sim.yielding import GiveWay

from .simhelpers import lane_swap, place

EAST, WEST = 0.0, math.pi
CLEAR = 2 * 0.35 + 0.3  # two radii plus the rule's margin [m]


def _stall_all(fleet, now=0.0):
    """Every robot's last progress at ``now`` [s]."""
    for robot in fleet.robots:
        fleet.stall.update(now, robot.id, fleet.progress.distance(robot.id, *robot.xy))


def _lane(count=4):
    fleet = Fleet(load_named("single_lane").first(count), SimConfig(yielding=True, workers=1))
    fleet.plan_all()
    return fleet


@pytest.fixture
def lane():
    """r2 (westbound) and r0 (eastbound) nose to nose under the passing bay; r1 parked at its goal.

    The fixed order (paths at t = 0) is r1, r3, r2, r0: r2 leads r0.
    """
    fleet = _lane(3)
    place(fleet, "r0", 11.2, 3.5, EAST)
    place(fleet, "r2", 12.1, 3.5, WEST)
    r1 = fleet.by_id["r1"]
    r1.plant.state[:2] = [r1.spec.goal.x, r1.spec.goal.y]
    r1.arrived_at = 0.0
    return fleet


def test_the_order_is_fixed_at_the_start():
    fleet = _lane()
    order = sorted(fleet.robots, key=lambda r: fleet.policy.rank(r.id))
    assert [r.id for r in order] == ["r1", "r3", "r2", "r0"]  # longest planned path first
    place(fleet, "r1", 20.0, 3.5, EAST)  # r1 has now the shortest way left ...
    assert fleet.by_id["r1"].weight() < fleet.by_id["r0"].weight()
    assert fleet.policy.rank("r1") < fleet.policy.rank("r0")  # ... and still goes first


def test_the_lower_robot_waits_in_the_bay_clear_of_the_leaders_path(lane):
    r0, r2 = lane.by_id["r0"], lane.by_id["r2"]
    assert lane.policy.obstructors(r2) == [r0] and lane.policy.obstructors(r0) == []
    path, (x, y) = lane.policy._refuge(r0, r2)
    assert 10.5 < x < 13.5 and 4.3 <= y <= 5.6 - 0.35  # in the bay, above the lane
    ahead = r2.reference.xy[r2.reference.s >= r2.reference.project(r2.xy)[0][0]]
    assert np.min(np.hypot(*(ahead - (x, y)).T)) >= CLEAR
    assert np.allclose(path.xy[-1], (x, y), atol=1e-6)
    assert np.min(np.hypot(*(path.xy - r2.xy).T)) >= 2 * 0.35  # its way there does not pass r2


def test_head_on_robots_obstruct_same_direction_and_higher_ones_do_not():
    fleet = _lane()
    r1 = place(fleet, "r1", 8.0, 3.5, EAST)  # ranks first
    r0 = place(fleet, "r0", 10.0, 3.5, EAST)  # ahead of r1 the same way: not in its way
    r2 = place(fleet, "r2", 13.0, 3.5, WEST)  # head-on: in the way of r1 and of r0
    place(fleet, "r3", 21.5, 0.8, WEST)  # in the eastern room, off r1's path
    assert fleet.policy.obstructors(r1) == [r2]
    assert fleet.policy.obstructors(r2) == [r0]  # r0 ranks below r2 ...
    assert fleet.policy.obstructors(r0) == []  # ... so r2 is never sent away for r0
    fleet.policy.step(0.0)  # nobody has stalled yet: nothing happens
    assert fleet.policy.giving_way == {}


def test_a_queue_backs_off_rear_first_to_separate_refuges():
    fleet = _lane()
    r1 = place(fleet, "r1", 8.5, 3.5, EAST)
    r2 = place(fleet, "r2", 10.6, 3.5, WEST)
    r3 = place(fleet, "r3", 12.6, 3.5, WEST)
    place(fleet, "r0", 3.5, 5.5, EAST)  # in the western room, off the lane
    assert fleet.policy.obstructors(r1) == [r3, r2]  # farthest from the leader first
    _stall_all(fleet)
    fleet.policy.step(5.0)
    ways = fleet.policy.giving_way
    assert sorted(ways) == ["r2", "r3"] and {w.blocker for w in ways.values()} == {"r1"}
    assert [e[1] for e in fleet.policy.events] == ["r3", "r2"]
    a, b = np.array(ways["r2"].refuge), np.array(ways["r3"].refuge)
    assert np.hypot(*(a - b)) >= CLEAR
    path = r1.reference.xy
    for xy in (a, b):
        assert np.min(np.hypot(*(path - xy).T)) >= CLEAR
    for rid in ("r2", "r3"):
        assert fleet.policy.locked("r1", rid) and fleet.policy.outranks("r1", rid)
        assert np.allclose(fleet.by_id[rid].reference.end, ways[rid].refuge)


def test_release_only_once_the_leader_has_gone_past_the_refuge(lane):
    r0, r2 = lane.by_id["r0"], lane.by_id["r2"]
    _stall_all(lane)
    lane.policy.step(5.0)
    way = lane.policy.giving_way["r0"]
    assert way.blocker == "r2" and lane.policy.locked("r0", "r2") and lane.policy.outranks("r2", "r0")
    r2.plant.state[:2] = [way.refuge[0] + 0.5, 3.5]  # beside the refuge, not yet past it
    lane.policy.step(7.0)
    assert "r0" in lane.policy.giving_way
    r2.plant.state[:2] = [way.refuge[0] - 2.5, 3.5]  # went by
    lane.policy.step(8.0)
    assert "r0" not in lane.policy.giving_way and not lane.policy.locked("r0", "r2")
    assert np.hypot(*(r0.reference.end - (r0.spec.goal.x, r0.spec.goal.y))) < 1e-6  # back to its goal
    assert lane.policy.events[-1][1:] == ("r0", "resumes", "r2")


def test_release_once_the_leader_arrived(lane):
    r2 = lane.by_id["r2"]
    _stall_all(lane)
    lane.policy.step(5.0)
    assert "r0" in lane.policy.giving_way
    r2.arrived_at = 6.0  # wherever it stands, it no longer drives
    lane.policy.step(6.05)
    assert lane.policy.giving_way == {} and lane.policy.locks == {}


def test_a_robot_giving_way_is_handed_to_a_higher_leader_it_obstructs():
    fleet = _lane()
    r1 = fleet.by_id["r1"]
    r1.plant.state[:2] = [r1.spec.goal.x, r1.spec.goal.y]
    r1.arrived_at = 0.0
    r0 = place(fleet, "r0", 9.0, 3.5, EAST)
    r2 = place(fleet, "r2", 12.0, 3.5, WEST)
    r3 = place(fleet, "r3", 14.5, 3.5, WEST)  # ranks above r2
    fleet.policy._send(0.0, r0, r2)
    assert fleet.policy.giving_way["r0"].blocker == "r2"
    assert fleet.policy.obstructors(r3) == [r0]
    _stall_all(fleet)
    fleet.policy.step(5.0)
    assert fleet.policy.giving_way["r0"].blocker == "r3"
    assert fleet.policy.locked("r0", "r3") and not fleet.policy.locked("r0", "r2")
    assert np.min(np.hypot(*(r3.reference.xy - fleet.policy.giving_way["r0"].refuge).T)) >= CLEAR


def test_no_refuge_in_a_lane_without_a_bay():
    fleet = Fleet(lane_swap(), SimConfig(yielding=True, workers=1))
    fleet.plan_all()
    a = place(fleet, "a", 4.5, 0.7, EAST)
    b = place(fleet, "b", 5.5, 0.7, WEST)
    leader, other = sorted((a, b), key=lambda r: fleet.policy.rank(r.id))
    assert fleet.policy.obstructors(leader) == [other]
    _stall_all(fleet)
    fleet.policy.step(5.0)
    assert fleet.policy.giving_way == {} and fleet.policy.events == []  # a deadlock, reported as such


def test_a_vain_refuge_search_waits_before_it_is_tried_again(monkeypatch):
    fleet = Fleet(lane_swap(), SimConfig(yielding=True, workers=1, yield_after_s=4.0))
    fleet.plan_all()
    place(fleet, "a", 4.5, 0.7, EAST)
    place(fleet, "b", 5.5, 0.7, WEST)
    calls = []
    real = fleet.policy._refuge
    monkeypatch.setattr(fleet.policy, "_refuge", lambda robot, leader: calls.append(robot.id) or real(robot, leader))
    _stall_all(fleet)
    for now in (5.0, 5.05, 8.95):
        fleet.policy.step(now)
    assert len(calls) == 1
    fleet.policy.step(9.0)  # yield_after_s later
    assert len(calls) == 2 and fleet.policy.giving_way == {}


def test_a_refuge_behind_the_leader_is_left_only_once_the_leader_moved_on(lane):
    r2 = lane.by_id["r2"]
    policy, progress = lane.policy, lane.progress
    refuge = (13.0, 4.7)  # in the bay, east of r2, which drives west: r2 is past it already
    way = GiveWay("r2", refuge, 0.0, progress.distance("r2", *r2.xy))
    assert progress.distance("r2", *r2.xy) < progress.distance("r2", *refuge) - CLEAR
    assert not policy.passed(r2, way)
    r2.plant.state[0] -= 0.5
    assert not policy.passed(r2, way)
    r2.plant.state[0] -= 1.0
    assert policy.passed(r2, way)


def test_refuges_keep_clear_of_parked_robots(lane):
    r0, r2, r1 = lane.by_id["r0"], lane.by_id["r2"], lane.by_id["r1"]
    r1.plant.state[:2] = [11.2, 4.8]  # parked in the bay's western half
    _, xy = lane.policy._refuge(r0, r2)
    assert np.hypot(*(np.array(xy) - r1.xy)) >= CLEAR


def test_lower_neighbours_within_the_guard_distance_are_seen_on_their_whole_trajectory(lane):
    from ommp_ros1.sim.yielding import GUARD_M
    r0, r2 = lane.by_id["r0"], lane.by_id["r2"]
    assert lane.policy.guards(GUARD_M - 0.01) and not lane.policy.guards(GUARD_M + 0.01)
    other = r0.published(braking_plan(0.0, r0.plant.state, lane.local_config), 0.35, 2.0)
    assert r2.weight() > other.weight  # r0 is r2's lower neighbour (1 m away) ...
    seen = lane._view(r2, other)
    assert seen.weight is None and np.allclose(seen.xy, other.xy)  # ... avoided all the same


def test_refuges_keep_off_every_robots_way_when_they_can():
    """Junction seed 0 jammed three robots in the crossing; the leader's obstructors must
    not be sent into the arms the others still need."""
    fleet = Fleet(load_named("junction"), SimConfig(yielding=True, workers=1))
    fleet.plan_all()
    place(fleet, "r0", 7.7, 10.9, EAST)
    place(fleet, "r1", 11.28, 11.03, WEST)
    leader = place(fleet, "r2", 11.21, 10.28, math.pi / 2)
    place(fleet, "r3", 10.78, 11.6, -math.pi / 2)
    movers = fleet.policy.obstructors(leader)
    assert movers
    for robot in movers:
        _, xy = fleet.policy._refuge(robot, leader)
        for other in fleet.robots:
            if other is not robot:
                assert np.min(np.hypot(*(remaining_way(other) - xy).T)) >= CLEAR, (robot.id, other.id)


def test_a_refuge_is_not_reached_through_another_robot():
    """Single_lane seed 3 at t = 11.95 s: r3 (westbound) stood behind r0, which had just been
    sent to the bay, with the leader r1 at the bay's eastern end. r3's refuge west of both was
    reached through r0 in the 1 m lane, and the three stood there for good."""
    fleet = _lane()
    leader = place(fleet, "r1", 12.99, 4.25, -2.77)
    r0 = place(fleet, "r0", 13.37, 3.59, 0.49)
    r3 = place(fleet, "r3", 14.12, 3.51, -2.1)
    place(fleet, "r2", 4.9, 3.4, WEST)  # far down the lane, westbound
    r0.follow(fleet.global_planner.plan("r0", r0.xy, (11.9, 4.7)))
    fleet.policy.giving_way["r0"] = GiveWay("r3", (11.9, 4.7), 11.8, 13.2)
    path, xy = fleet.policy._refuge(r3, leader)
    for where in (leader.xy, r0.xy, (11.9, 4.7)):
        assert np.min(np.hypot(*(path.xy - where).T)) >= 2 * 0.35, where
    assert xy[0] > r0.xy[0]  # it backs off east


def test_a_robot_waiting_on_a_higher_leaders_way_obstructs_it_whatever_its_heading():
    """Single_lane seed 4: r2 waited at the bay's western end for r0 while r3, ranked above
    both, came west through the bay; heading r3's way, r2 did not count as in its way, and
    waited there for good."""
    fleet = _lane()
    leader = place(fleet, "r1", 8.0, 3.5, EAST)
    r2 = place(fleet, "r2", 10.0, 3.5, EAST)
    r2.follow(fleet.global_planner.plan("r2", r2.xy, (10.8, 3.5)))  # the last of its way to a refuge
    place(fleet, "r3", 21.5, 0.8, WEST)
    place(fleet, "r0", 3.5, 5.5, EAST)
    assert fleet.policy.obstructors(leader) == []  # driving its way, r2 would move off by itself
    fleet.policy.giving_way["r2"] = GiveWay("r3", (10.8, 3.5), 0.0, 9.0)
    assert fleet.policy.obstructors(leader) == [r2]  # waiting there, it would not


def test_a_robot_giving_way_is_not_replanned_to_its_goal(lane, monkeypatch):
    """Single_lane seed 0: a replan r0 had asked for before it was sent to a refuge was answered
    with a path to its goal, back into its leader's way, where both stood for good."""
    r0 = lane.by_id["r0"]
    _stall_all(lane)
    lane.policy.step(5.0)
    refuge = lane.policy.giving_way["r0"].refuge
    asked = []
    monkeypatch.setattr(lane, "_replan", lambda robot, why, inbox: asked.append(robot.id))
    lane._pending.update({"r0": "common set", "r2": "common set"})
    lane._answer_replans()
    assert asked == ["r2"] and not lane._pending  # r2, not giving way, is still answered
    assert np.allclose(r0.reference.end, refuge)


def test_a_leader_stalled_twice_the_time_has_whoever_stands_on_its_way_obstruct_it():
    """Junction seed 0: r1 and r3 crossed each other's way in the 1.2 m crossing, neither
    heading back along the other's path, and stood there for good."""
    fleet = _lane()
    r1 = place(fleet, "r1", 8.0, 3.5, EAST)
    r0 = place(fleet, "r0", 10.0, 3.5, EAST)  # on r1's way, driving the same way
    place(fleet, "r2", 21.5, 0.8, WEST)
    place(fleet, "r3", 2.5, 5.0, WEST)  # in the western room, near its goal
    _stall_all(fleet, now=0.0)
    wait = fleet.config.yield_after_s
    fleet.now = 2 * wait - 0.05
    assert fleet.policy.obstructors(r1) == []  # it may still move off by itself
    fleet.now = 2 * wait
    assert fleet.policy.obstructors(r1) == [r0]
