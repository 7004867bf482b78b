"""The ``sim`` verb: bad input fails before anything runs; a short run writes every output."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from maphelpers import write_robots
from ommp_ros1.cli import main
from ommp_ros1.sim.output import SUMMARY_KEYS


def run_sim(*argv):
    return main(["sim", *argv])


@pytest.mark.parametrize("argv, message", [
    (["--scenario", "mall"], "unknown scenario 'mall'"),
    (["--scenario", "queuing", "--robots-count", "99"], "asked for 99 robots, the scenario has 4"),
    (["--scenario", "queuing", "--max-time", "-1"], "max_time_s must be > 0"),
    (["--scenario", "queuing", "--workers", "-1"], "workers must be >= 0"),
])
def test_bad_input_is_an_error_before_anything_runs(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert run_sim(*argv, "--out", str(out)) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_robots_file_that_does_not_fit_the_map(tmp_path, room, capsys):
    robots = write_robots(tmp_path, [("a", (0.6, 1.4, 0.0), (9.0, 1.4, 0.0))])
    out = tmp_path / "out"
    assert run_sim("--map", str(room), "--robots", str(robots), "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert "robot a: goal (9.00, 1.40) is off the map" in err
    assert not out.exists()


def test_a_run_that_cannot_finish_writes_what_it_has(tmp_path, room, capsys):
    robots = write_robots(tmp_path, [("a", (0.6, 1.4, 0.0), (3.4, 1.4, 0.0))])
    out = tmp_path / "out"
    status = run_sim("--map", str(room), "--robots", str(robots), "--max-time", "0.5", "--out", str(out))
    assert status == 1  # not every robot arrived
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == list(SUMMARY_KEYS)
    assert summary["stop_reason"] == "max time 0.5 s reached"
    assert summary["makespan_s"] is None and summary["robots"][0]["reached"] is False
    assert summary["robots"][0]["path_length_m"] > 2.7
    rows = list(csv.DictReader(open(out / "trajectories.csv")))
    times = np.array([float(r["t"]) for r in rows])
    assert np.all(np.diff(times) <= 0.05 + 1e-9) and times[-1] == pytest.approx(0.5)
    assert float(rows[-1]["x"]) > 0.6  # it moved
    events = json.loads((out / "events.json").read_text())
    assert set(events) == {"collisions", "obstacle_contacts", "replans", "yielding", "make_way"}
    for name in ("trajectories.png", "speeds.png", "separation.png", "solve_times.png", "animation.gif"):
        assert (out / name).stat().st_size > 1000, name
    assert "0/1 robots arrived" in capsys.readouterr().out


@pytest.mark.parametrize("flags, expected", [([], (False, False)), (["--make-way"], (True, False)),
                                             (["--yielding", "--make-way"], (True, True))])
def test_the_rules_beyond_the_paper_are_switched_on_by_their_flags(tmp_path, monkeypatch, flags, expected):
    import ommp_ros1.sim.run as sim_run
    seen = []

    def fake_simulate(scenario, config, out, **kwargs):
        seen.append((config.make_way, config.yielding))
        raise KeyboardInterrupt  # stop before anything runs

    monkeypatch.setattr(sim_run, "simulate", fake_simulate)
    with pytest.raises(KeyboardInterrupt):
        run_sim("--scenario", "queuing", *flags, "--out", str(tmp_path / "out"))
    assert seen == [expected]
