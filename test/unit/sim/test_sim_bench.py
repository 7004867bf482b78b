"""``bench sim --seeds``: each case and rule over perturbed starts, rates and medians, ratios of medians.

The simulator runs are replaced by canned outcomes (one per call, in order), so
these tests check the benchmark's bookkeeping, not the planners.
"""
from __future__ import annotations

import argparse
import json

import pytest

import ommp_ros1.sim.run as simrun
from ommp_ros1.bench import sim as bench_sim
from ommp_ros1.errors import ConfigError


def _figures(arrived, makespan, collisions=0, contacts=0, deadlock=None):
    complete = arrived == 8
    return {"arrived": arrived, "robots": 8, "makespan_s": makespan if complete else None,
            "sum_of_arrival_s": 8 * makespan if complete else None,
            "makespan_over_bound": makespan / 10.0 if complete else None,
            "sum_over_bounds": makespan / 12.0 if complete else None, "collisions": collisions,
            "obstacle_contacts": contacts, "deadlock": deadlock, "min_separation_m": 0.75,
            "stop_reason": "all robots arrived" if complete else "deadlock", "wall_s": 5.0,
            "wall_over_simulated": 0.5, "setup_s": 0.5, "simulated_s": 10.0, "cpu_over_simulated": 0.9,
            "free_cores_wall_over_simulated": 0.5, "workers": 1, "solve_ms": {"median": 3.0, "p95": 9.0},
            "fallbacks": 0, "peak_rss_mb": 200.0}


@pytest.fixture
def canned(monkeypatch):
    """remaining: seeds 0-2 = complete 12 s, a collision at 14 s, a deadlock; id: complete 15, 16, 17 s."""
    outcomes = [_figures(8, 12.0), _figures(8, 14.0, collisions=2), _figures(6, 0, deadlock={"t": 30.0}),
                _figures(8, 15.0), _figures(8, 16.0, contacts=1), _figures(8, 17.0)]
    starts = []

    def run_case(scenario, config, out_dir=None, planners=None):
        starts.append((config.priority, scenario.robots[0].start))
        return dict(outcomes[len(starts) - 1])
    monkeypatch.setattr(bench_sim, "run_case", run_case)
    monkeypatch.setattr(simrun, "shipped_configs", lambda: (None, None))
    return starts


def _args(tmp_path, *extra):
    parser = argparse.ArgumentParser()
    bench_sim.register(parser)
    return parser.parse_args(["--cases", "warehouse-8", "--json", str(tmp_path / "sim.json"), *extra])


def test_rates_and_medians_over_seeds(tmp_path, canned):
    assert bench_sim.run(_args(tmp_path, "--seeds", "3")) == 0
    case = json.loads((tmp_path / "sim.json").read_text())["cases"]["warehouse-8"]
    rem, fixed = case["remaining"], case["id"]
    assert rem["runs"] == 3 and rem["collision_runs"] == 1 and rem["deadlock_rate"] == pytest.approx(1 / 3, abs=1e-4)
    assert rem["complete_rate"] == pytest.approx(2 / 3, abs=1e-4) and rem["median_makespan_s"] == 13.0
    assert rem["median_makespan_over_bound"] == pytest.approx(1.3)
    assert fixed["contact_runs"] == 1 and fixed["median_makespan_s"] == 16.0
    assert case["ratio_remaining_over_id"]["makespan_s"] == pytest.approx(13.0 / 16.0, abs=1e-4)
    assert [r["seed"] for r in rem["seeds"]] == [0, 1, 2]


def test_each_seed_moves_the_starts_and_both_rules_see_the_same_ones(tmp_path, canned):
    bench_sim.run(_args(tmp_path, "--seeds", "3"))
    remaining = [start for rule, start in canned if rule == "remaining"]
    fixed = [start for rule, start in canned if rule == "id"]
    assert remaining == fixed and len(set(remaining)) == 3


def test_one_seed_is_the_scenario_as_shipped(tmp_path, canned):
    from ommp_ros1.scenario import load_named
    bench_sim.run(_args(tmp_path, "--priorities", "remaining"))
    assert canned == [("remaining", load_named("warehouse", 8).robots[0].start)]
    entry = json.loads((tmp_path / "sim.json").read_text())["cases"]["warehouse-8"]["remaining"]
    assert entry["makespan_s"] == 12.0 and "seeds" not in entry


def test_zero_seeds_is_an_error(tmp_path, canned):
    with pytest.raises(SystemExit, match="--seeds"):
        bench_sim.run(_args(tmp_path, "--seeds", "0"))


def test_local_config_replaces_the_shipped_local_planner_parameters(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(bench_sim, "run_case",
                        lambda scenario, config, out_dir=None, planners=None: seen.append(planners) or _figures(8, 12.0))
    yaml_file = tmp_path / "reach.yaml"
    yaml_file.write_text("barrier: {hard_within_reach: true}\n")
    assert bench_sim.run(_args(tmp_path, "--priorities", "remaining", "--local-config", str(yaml_file))) == 0
    assert seen[0][1].barrier.hard_within_reach is True


def test_a_local_config_with_an_unknown_key_is_an_error_naming_the_file(tmp_path):
    yaml_file = tmp_path / "typo.yaml"
    yaml_file.write_text("barrier: {hard_within_rech: true}\n")
    with pytest.raises(ConfigError, match="typo.yaml.barrier: unknown key.*hard_within_rech"):
        bench_sim.run(_args(tmp_path, "--local-config", str(yaml_file)))
