"""``bench deadlock``: the scenario families multi-robot planners deadlock on, over many seeds.

Families (shipped scenarios): ``circle_swap`` (8 robots on a circle swap to
antipodal points in open space), ``single_lane`` (a 1 m corridor with one
passing bay, two robots from each end), ``junction`` (a four-way junction of
1.2 m corridors, one robot per room crossing to the opposite room). Each runs
``--seeds`` times with every start moved by up to 5 cm and 0.1 rad (``sim
--seed S``), with each of ``--rules``: ``paper`` is OM-MP's priority rule with
the local planner as shipped (``config/local_planner.yaml``, so with its
fleet-safety additions: guard, off-plan neighbours first, evading), and
``yielding`` adds the yielding rule of ``sim/yielding.py``, ``make_way`` the
make-way rule of ``sim/make_way.py`` instead. Per family and rule
it prints the share of robots that arrived, the share of runs where all
arrived, the share stopped as deadlocked (no progress for ``stall_time_s``),
runs with a collision between robots, runs where a robot's disc touched a wall,
and the median makespan of the complete runs.

``--json FILE`` writes ``{"families": {FAMILY: {RULE: {"arrival_rate",
"complete_rate", "deadlock_rate", "collision_runs", "contact_runs", "median_makespan_s",
"median_wall_s", "runs", "seeds": [one entry per seed]}}}}``.
"""
from __future__ import annotations

import argparse
import fcntl
import json
from pathlib import Path
from typing import Any, Dict, List, Optional

from .. import scenario as scenarios
from ..sim.config import SimConfig
from ..sim.run import perturbed
from ._simruns import add_local_config_option, over_seeds, planners_for, quiet, run_case, table, with_config, write_json

HELP = "deadlock families (circle swap, single lane, junction) over seeds: arrival and deadlock rates"

FAMILIES = ("circle_swap", "single_lane", "junction")
RULES = {"paper": {"yielding": False}, "yielding": {"yielding": True}, "make_way": {"make_way": True}}
COLUMNS = ("family", "rule", "runs", "arrival_rate", "complete_rate", "deadlock_rate", "collision_runs", "contact_runs",
           "median_makespan_s", "median_wall_s")


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench deadlock``."""
    parser.add_argument("--families", nargs="+", choices=FAMILIES, default=list(FAMILIES), metavar="NAME",
                        help=f"families to run (default all: {', '.join(FAMILIES)})")
    parser.add_argument("--seeds", type=int, default=10, help="perturbed runs per family and rule (default 10)")
    parser.add_argument("--rules", nargs="+", choices=tuple(RULES), default=list(RULES),
                        help="paper (OM-MP as published), yielding and/or make_way (our rules)")
    parser.add_argument("--max-time", type=float, default=60.0, help="simulated time limit per run [s]")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes per run solving the local planners (default: the simulator's, "
                             "one per core with >= 4 robots each; the figures do not depend on it)")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON (after every run)")
    add_local_config_option(parser)
    parser.add_argument("--merge", action="store_true",
                        help="keep the other families and rules in the --json file, also those that "
                             "benchmarks running at the same time write (runs split up)")


def run(args: argparse.Namespace) -> int:
    """Run every family, rule and seed; print the rates (and write them after every run)."""
    quiet()
    if args.seeds < 1:
        raise SystemExit("--seeds must be >= 1")
    doc: Dict[str, Any] = {"families": {}}
    if args.merge and args.json and Path(args.json).is_file():
        _parse(args.json, Path(args.json).read_text())  # a bad file stops the benchmark before any run
    planners = planners_for(args)  # once: every run of this benchmark uses the same parameters
    rows = []
    for family in args.families:
        for rule in args.rules:
            extra = {} if args.workers is None else {"workers": args.workers}
            config = with_config(SimConfig(), max_time_s=args.max_time, **RULES[rule], **extra)
            runs: List[Dict[str, Any]] = []
            for seed in range(args.seeds):
                runs.append(_one(family, seed, config, planners))
                print(f"{family} {rule} seed {seed}: {runs[-1]['arrived']}/{runs[-1]['robots']} arrived, "
                      f"{runs[-1]['stop_reason']}, wall {runs[-1]['wall_s']:.0f} s", flush=True)
                doc["families"].setdefault(family, {})[rule] = over_seeds(runs)
                if args.merge and args.json:
                    _merge(args.json, family, rule, doc["families"][family][rule])
                else:
                    write_json(args.json, doc)
            entry = doc["families"][family][rule]
            rows.append({"family": family, "rule": rule, **{k: v for k, v in entry.items() if k != "seeds"}})
            print(table([rows[-1]], COLUMNS), flush=True)
    print()
    print(table(rows, COLUMNS))
    return 0


def _merge(path: str, family: str, rule: str, entry: Dict[str, Any]) -> None:
    """Put ``entry`` into ``path`` under ``family`` and ``rule``, keeping every other entry.

    Read, update and write happen under an exclusive lock of the file, so several
    benchmarks started with ``--merge`` on the same file (families or rules run in
    parallel) do not drop each other's entries.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.seek(0)
        text = fh.read()
        doc = _parse(path, text) if text.strip() else {"families": {}}
        doc["families"].setdefault(family, {})[rule] = entry
        fh.seek(0)
        fh.truncate()
        fh.write(json.dumps(doc, indent=1) + "\n")


def _parse(path: str, text: str) -> Dict[str, Any]:
    """The result document in ``text`` (the contents of ``path``); SystemExit naming the file if it is none."""
    try:
        doc = json.loads(text)
    except ValueError as err:
        raise SystemExit(f"--merge: cannot read {path}: {err}") from err
    if not isinstance(doc, dict) or not isinstance(doc.get("families"), dict):
        raise SystemExit(f"--merge: {path} is not a bench deadlock result (no \"families\" object)")
    return doc


def _one(family: str, seed: int, config: SimConfig, planners) -> Dict[str, Any]:
    scenario = perturbed(scenarios.load_named(family), seed)
    figures = run_case(scenario, config, planners=planners)
    return {"seed": seed, "arrived": figures["arrived"], "robots": figures["robots"],
            "makespan_s": figures["makespan_s"], "collisions": figures["collisions"],
            "deadlock": figures["deadlock"], "stop_reason": figures["stop_reason"],
            "wall_s": figures["wall_s"], "min_separation_m": figures["min_separation_m"],
            "obstacle_contacts": figures["obstacle_contacts"]}
