"""``bench sim``: whole-fleet runs of the simulator, ``--priority remaining`` against ``id``.

Cases (names for ``--cases``): ``warehouse-8``, ``warehouse-16``, ``warehouse-32``
(the shipped warehouse, first N robots), ``random-16``, and ``movingai-25``,
``movingai-50``, ``movingai-100`` (MovingAI ``warehouse-10-20-10-2-1``,
scenario ``random-1``, 1 m cells, first N agents). Each case runs with the
paper's priority (longer remaining path first) and with a fixed order by id, in
the same process, and prints per run: robots arrived, makespan and sum of
arrival times over their rest-to-rest lower bounds, collisions, smallest
separation, deadlock, wall time, wall / simulated time (the target is <= 1) and
CPU / simulated time (the simulator's and its workers' CPU: what other load on
the machine does not change) and the wall / simulated time it would take with a
free core per process (from the CPU times of the critical path, see
``Fleet.run``), the worker processes (``--workers``), solve time
median and p95, fallbacks, and the peak memory (this process's peak so far plus
each worker's: the most the run held at once); then the ratio
remaining / id of makespan and sum of arrivals. Targets (issue 6): warehouse-32
all arrive, no collision, makespan <= 1.3 x bound, sum <= 1.3 x bounds, wall <=
simulated, memory <= 2 GB; movingai-100 all arrive, no collision or deadlock.

``--seeds N`` (N > 1) runs each case and rule N times, with every start moved by
up to 5 cm and 0.1 rad (``sim --seed S``, S = 0..N-1), prints each run and then
per case and rule the runs with a collision, with a wall contact, deadlocked and
complete, and the medians of makespan and sum of arrivals over their bounds and of
wall / simulated time. At 16 robots and more one run says little: runs of the same
code a few centimetres apart at the start range from no collision to four.

``--json FILE`` writes ``{"cases": {CASE: {"remaining": {...}, "id": {...},
"ratio_remaining_over_id": {...}}}}``; with ``--seeds`` each rule's entry holds
the rates and medians and, under ``"seeds"``, every run's figures, and the ratios
are of the medians.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any, Dict

from .. import scenario as scenarios
from ..sim.config import SimConfig
from ._simruns import (add_local_config_option, median, over_seeds, planners_for, quiet, ratio, run_case, table,
                       with_config, write_json)

HELP = "fleet simulations (warehouse, random, MovingAI): --priority remaining vs id, same run"

MOVINGAI_DIR = os.environ.get("OMMP_MOVINGAI", "/work/shared/benchmarks/movingai")
CASES = ("warehouse-8", "warehouse-16", "warehouse-32", "random-16", "movingai-25", "movingai-50",
         "movingai-100")
EXTRA_CASES = ("warehouse-4", "random-8")  # on request only: fleet_e2e's fleet, the behaviour tests' random
COLUMNS = ("case", "priority", "arrived", "robots", "makespan_s", "makespan_over_bound", "sum_over_bounds",
           "collisions", "min_separation_m", "stopped", "setup_s", "wall_s", "simulated_s", "wall_over_simulated",
           "cpu_over_simulated", "free_cores_wall_over_simulated", "workers", "solve_median_ms", "solve_p95_ms", "fallbacks", "peak_rss_mb")
SEED_COLUMNS = ("case", "priority", "runs", "arrival_rate", "complete_rate", "deadlock_rate", "collision_runs",
                "contact_runs", "median_makespan_over_bound", "median_sum_over_bounds", "median_wall_over_simulated")


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench sim``."""
    parser.add_argument("--cases", nargs="+", choices=CASES + EXTRA_CASES, default=list(CASES), metavar="CASE",
                        help=f"cases to run (default all: {', '.join(CASES)}; also {', '.join(EXTRA_CASES)})")
    parser.add_argument("--max-time", type=float, default=180.0, help="simulated time limit per run [s]")
    parser.add_argument("--movingai", default=MOVINGAI_DIR, help="folder with maps/ and scen/ of MovingAI")
    parser.add_argument("--out", default=None, help="also write each run's trajectories and summary here")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    parser.add_argument("--workers", type=int, default=0,
                        help="processes solving the local planners (0: one per core, 1: serial)")
    parser.add_argument("--seeds", type=int, default=1,
                        help="runs per case and rule: 1 = the scenario as shipped (default); N > 1 = seeds "
                             "0..N-1 with every start moved by up to 5 cm and 0.1 rad, figures over the seeds")
    parser.add_argument("--priorities", nargs="+", choices=("remaining", "id"), default=["remaining", "id"],
                        help="priority rules to run per case (default both, compared in the same run)")
    parser.add_argument("--one-way", action="store_true",
                        help="narrow corridors become one-way streets (global_planner/one_way.py)")
    parser.add_argument("--make-way", action="store_true",
                        help="a robot parked at its goal steps aside for robots it shuts in (sim/make_way.py)")
    add_local_config_option(parser)


def load_case(case: str, movingai_dir: str) -> scenarios.Scenario:
    """The scenario of a case name."""
    name, count = case.rsplit("-", 1)
    if name == "movingai":
        folder = Path(movingai_dir)
        return scenarios.load_movingai(folder / "maps" / "warehouse-10-20-10-2-1.map",
                                       folder / "scen" / "warehouse-10-20-10-2-1-random-1.scen",
                                       cell=1.0, robots_count=int(count))
    return scenarios.load_named(name, int(count))


def run(args: argparse.Namespace) -> int:
    """Run the cases and print the table."""
    quiet()
    if args.seeds < 1:
        raise SystemExit("--seeds must be >= 1")
    from ..sim.run import with_one_way
    planners = planners_for(args)  # once: every case of this run uses the same parameters
    if args.one_way:
        planners = (with_one_way(planners[0]), planners[1])
    base = with_config(SimConfig(), max_time_s=args.max_time, workers=args.workers, make_way=args.make_way)
    columns = COLUMNS if args.seeds == 1 else SEED_COLUMNS
    doc: Dict[str, Any] = {"one_way": args.one_way, "make_way": args.make_way, "cases": {}}
    rows = []
    for case in args.cases:
        scenario = load_case(case, args.movingai)
        entry: Dict[str, Any] = {}
        for priority in args.priorities:
            config = with_config(base, priority=priority)
            if args.seeds == 1:
                out = Path(args.out) / f"{case}-{priority}" if args.out else None
                entry[priority] = run_case(scenario, config, out, planners)
                rows.append(_row(case, priority, entry[priority]))
            else:
                entry[priority] = _seeded(case, scenario, priority, config, planners, args)
                rows.append(_seed_row(case, priority, entry[priority]))
            print(table([rows[-1]], columns), flush=True)
        _ratios(entry, args.seeds > 1)
        doc["cases"][case] = entry
        write_json(args.json, doc)  # after every case, so a long run keeps what it measured
    print()
    print(table(rows, columns))
    for case, entry in doc["cases"].items():
        if "ratio_remaining_over_id" not in entry:
            continue
        r = entry["ratio_remaining_over_id"]
        print(f"{case}: remaining / id  makespan {r['makespan_s']}  sum of arrivals {r['sum_of_arrival_s']}")
    return 0


def _seeded(case: str, scenario: scenarios.Scenario, priority: str, config: SimConfig, planners,
            args: argparse.Namespace) -> Dict[str, Any]:
    """Runs of ``scenario`` with seeds 0..N-1, each printed; their rates and medians."""
    from ..sim.run import perturbed
    runs = []
    for seed in range(args.seeds):
        out = Path(args.out) / f"{case}-{priority}-seed{seed}" if args.out else None
        figures = run_case(perturbed(scenario, seed), config, out, planners)
        runs.append({"seed": seed, **figures})
        print(f"{case} {priority} seed {seed}: {figures['arrived']}/{figures['robots']} arrived, "
              f"{figures['collisions']} collisions (closest {figures['min_separation_m']} m), "
              f"{figures['obstacle_contacts']} wall contacts, {figures['stop_reason']}, "
              f"makespan {figures['makespan_over_bound']} x bound", flush=True)
    entry = over_seeds(runs)
    for key in ("makespan_over_bound", "sum_over_bounds", "wall_over_simulated", "sum_of_arrival_s"):
        entry[f"median_{key}"] = median([r[key] for r in runs])
    return entry


def _ratios(entry: Dict[str, Any], seeded: bool) -> None:
    """remaining / id of makespan and sum of arrivals (of the medians over seeds if ``seeded``)."""
    if "remaining" in entry and "id" in entry:
        prefix = "median_" if seeded else ""
        entry["ratio_remaining_over_id"] = {
            key: ratio(entry["remaining"][prefix + key], entry["id"][prefix + key])
            for key in ("makespan_s", "sum_of_arrival_s")}


def _seed_row(case: str, priority: str, entry: Dict[str, Any]) -> Dict[str, Any]:
    return {"case": case, "priority": priority, **{k: entry[k] for k in SEED_COLUMNS[2:]}}


def _row(case: str, priority: str, f: Dict[str, Any]) -> Dict[str, Any]:
    return {"case": case, "priority": priority, "arrived": f["arrived"], "robots": f["robots"],
            "makespan_s": f["makespan_s"], "makespan_over_bound": f["makespan_over_bound"],
            "sum_over_bounds": f["sum_over_bounds"], "collisions": f["collisions"],
            "min_separation_m": f["min_separation_m"], "stopped": f["stop_reason"].split(" ")[0],
            "setup_s": f["setup_s"], "wall_s": f["wall_s"], "simulated_s": f["simulated_s"], "wall_over_simulated": f["wall_over_simulated"],
            "cpu_over_simulated": f["cpu_over_simulated"],
            "free_cores_wall_over_simulated": f["free_cores_wall_over_simulated"], "workers": f["workers"],
            "solve_median_ms": f["solve_ms"]["median"], "solve_p95_ms": f["solve_ms"]["p95"],
            "fallbacks": f["fallbacks"], "peak_rss_mb": f["peak_rss_mb"]}
