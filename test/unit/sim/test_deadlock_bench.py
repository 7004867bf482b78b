"""``bench deadlock``'s bookkeeping: rates, a JSON written after every run, ``--merge``, bad files.

The simulator runs are replaced by canned outcomes, so these tests check the
benchmark's arithmetic and files, not the planners.
"""
from __future__ import annotations

import argparse
import json

import pytest

from ommp_ros1.bench import deadlock


def _args(tmp_path, **changes):
    parser = argparse.ArgumentParser()
    deadlock.register(parser)
    args = parser.parse_args(["--json", str(tmp_path / "dl.json")])
    for key, value in changes.items():
        setattr(args, key, value)
    return args


def _outcome(seed, arrived, deadlock_at=None, collisions=0, makespan=None, contacts=0):
    return {"seed": seed, "arrived": arrived, "robots": 4, "makespan_s": makespan, "collisions": collisions,
            "deadlock": None if deadlock_at is None else {"t": deadlock_at, "robots": []},
            "stop_reason": "deadlock" if deadlock_at else "all robots arrived", "wall_s": 1.0,
            "min_separation_m": 0.8, "obstacle_contacts": contacts}


@pytest.fixture
def canned(monkeypatch):
    """Seed 0 complete (makespan 20 s), seed 1 deadlocked with 2 of 4 arrived, seed 2 complete (24 s)
    with a collision and wall contacts."""
    table = {0: _outcome(0, 4, makespan=20.0), 1: _outcome(1, 2, deadlock_at=30.0),
             2: _outcome(2, 4, collisions=1, makespan=24.0, contacts=3)}
    monkeypatch.setattr(deadlock, "planners_for", lambda args: (None, None))
    monkeypatch.setattr(deadlock, "_one", lambda family, seed, config, planners: dict(table[seed]))


def test_rates_over_seeds(tmp_path, canned):
    assert deadlock.run(_args(tmp_path, seeds=3, families=["single_lane"], rules=["paper"])) == 0
    entry = json.loads((tmp_path / "dl.json").read_text())["families"]["single_lane"]["paper"]
    assert entry["runs"] == 3 and entry["arrival_rate"] == pytest.approx(10 / 12, abs=1e-4)
    assert entry["complete_rate"] == pytest.approx(2 / 3, abs=1e-4)
    assert entry["deadlock_rate"] == pytest.approx(1 / 3, abs=1e-4)
    assert entry["collision_runs"] == 1 and entry["contact_runs"] == 1 and entry["median_makespan_s"] == 22.0
    assert [s["seed"] for s in entry["seeds"]] == [0, 1, 2]


def test_local_config_replaces_the_shipped_local_planner_parameters(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(deadlock, "_one", lambda family, seed, config, planners: seen.append(planners)
                        or _outcome(seed, 4, makespan=20.0))
    yaml_file = tmp_path / "room.yaml"
    yaml_file.write_text("barrier: {braking_room_steps: 1}\n")
    args = _args(tmp_path, seeds=1, families=["circle_swap"], rules=["paper"], local_config=str(yaml_file))
    assert deadlock.run(args) == 0
    assert seen[0][1].barrier.braking_room_steps == 1


def test_the_file_holds_every_run_finished_before_a_failure(tmp_path, monkeypatch, canned):
    real = deadlock._one

    def one(family, seed, config, planners):
        if seed == 2:
            raise KeyboardInterrupt
        return real(family, seed, config, planners)
    monkeypatch.setattr(deadlock, "_one", one)
    with pytest.raises(KeyboardInterrupt):
        deadlock.run(_args(tmp_path, seeds=3, families=["junction"], rules=["yielding"]))
    entry = json.loads((tmp_path / "dl.json").read_text())["families"]["junction"]["yielding"]
    assert entry["runs"] == 2


def test_merge_keeps_the_other_entries_and_replaces_its_own(tmp_path, canned):
    deadlock.run(_args(tmp_path, seeds=1, families=["junction"], rules=["paper"]))
    deadlock.run(_args(tmp_path, seeds=2, families=["junction", "single_lane"], rules=["yielding"], merge=True))
    deadlock.run(_args(tmp_path, seeds=3, families=["junction"], rules=["paper"], merge=True))
    doc = json.loads((tmp_path / "dl.json").read_text())["families"]
    assert doc["junction"]["paper"]["runs"] == 3 and doc["junction"]["yielding"]["runs"] == 2
    assert doc["single_lane"]["yielding"]["runs"] == 2
    deadlock.run(_args(tmp_path, seeds=1, families=["junction"], rules=["paper"]))  # no --merge: replaced
    assert list(json.loads((tmp_path / "dl.json").read_text())["families"]) == ["junction"]


@pytest.mark.parametrize("text", ["{not json", "[1, 2]", '{"cases": {}}'])
def test_merge_into_a_file_that_is_no_result_is_an_error_naming_it(tmp_path, canned, text):
    target = tmp_path / "dl.json"
    target.write_text(text)
    with pytest.raises(SystemExit, match="dl.json"):
        deadlock.run(_args(tmp_path, seeds=1, families=["junction"], rules=["paper"], merge=True))
    assert target.read_text() == text  # nothing lost


def test_no_seeds_is_an_error(tmp_path, canned):
    with pytest.raises(SystemExit, match="--seeds"):
        deadlock.run(_args(tmp_path, seeds=0))


def test_workers_reach_the_simulator_and_bad_counts_are_refused(tmp_path, monkeypatch, canned):
    seen = []
    monkeypatch.setattr(deadlock, "_one", lambda family, seed, config, planners:
                        seen.append(config.workers) or _outcome(seed, 4, makespan=20.0))
    deadlock.run(_args(tmp_path, seeds=1, families=["junction"], rules=["paper", "yielding"], workers=1))
    assert seen == [1, 1]
    with pytest.raises(ValueError, match="workers"):
        deadlock.run(_args(tmp_path, seeds=1, families=["junction"], rules=["paper"], workers=-1))


def test_merging_benchmarks_that_run_at_the_same_time_keep_each_others_entries(tmp_path, monkeypatch, canned):
    real = deadlock._one
    started = []

    def one(family, seed, config, planners):
        if family == "junction" and seed == 1 and not started:  # another benchmark writes meanwhile
            started.append(True)
            deadlock.run(_args(tmp_path, seeds=1, families=["single_lane"], rules=["yielding"], merge=True))
        return real(family, seed, config, planners)
    monkeypatch.setattr(deadlock, "_one", one)
    deadlock.run(_args(tmp_path, seeds=2, families=["junction"], rules=["paper"], merge=True))
    doc = json.loads((tmp_path / "dl.json").read_text())["families"]
    assert doc["junction"]["paper"]["runs"] == 2 and doc["single_lane"]["yielding"]["runs"] == 1
