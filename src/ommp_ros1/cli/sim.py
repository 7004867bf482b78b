"""``sim``: run a fleet in the ROS-free simulator and write trajectories, a summary and plots."""
from __future__ import annotations

import argparse
import sys

from .. import scenario as scenarios
from ..config import from_dict
from ..sim.config import PRIORITIES, SimConfig
from ._common import add_scenario_arguments

HELP = "simulate a fleet (global + local planners + bases) in lockstep and write the results"


def register(parser: argparse.ArgumentParser) -> None:
    """Add the scenario choice and the run options."""
    add_scenario_arguments(parser)
    parser.add_argument("--seed", type=int, default=None,
                        help="perturb every start by up to 5 cm and 0.1 rad with this seed")
    parser.add_argument("--max-time", type=float, default=SimConfig.max_time_s,
                        help=f"stop after this much simulated time [s] (default {SimConfig.max_time_s:g})")
    parser.add_argument("--priority", choices=PRIORITIES, default="remaining",
                        help="remaining: longer remaining path first (the paper); id: fixed order")
    parser.add_argument("--no-replan", action="store_true", help="switch the replanning (Algorithm 3) off")
    parser.add_argument("--yielding", action="store_true",
                        help="the yielding rule beyond the paper (sim/yielding.py)")
    parser.add_argument("--one-way", action="store_true",
                        help="narrow corridors become one-way (global_planner/one_way.py; beyond the paper)")
    parser.add_argument("--make-way", action="store_true",
                        help="a robot parked at its goal steps aside for robots it shuts in (sim/make_way.py)")
    parser.add_argument("--workers", type=int, default=SimConfig.workers,
                        help="processes solving the local planners (0: one per core; same results for any value)")
    parser.add_argument("--out", required=True, help="folder for trajectories.csv, summary.json, plots")


def run(args: argparse.Namespace) -> int:
    """Load the scenario, run it with a progress bar on stderr, print the outcome."""
    from ..sim.run import perturbed, shipped_configs, simulate, with_one_way  # heavy imports after argument errors
    config = from_dict(SimConfig, {"max_time_s": args.max_time, "priority": args.priority,
                                   "replan": not args.no_replan, "workers": args.workers,
                                   "yielding": args.yielding, "make_way": args.make_way}, "sim")
    scenario = perturbed(scenarios.from_args(args), args.seed)
    global_config, local_config = shipped_configs()  # what the nodes run with
    if args.one_way:
        global_config = with_one_way(global_config)
    bar, update = _progress(len(scenario.robots), args.max_time)
    try:
        result = simulate(scenario, config, args.out, on_cycle=update, global_config=global_config,
                          local_config=local_config)
    finally:
        bar.close()
    arrived = sum(r.arrived_at is not None for r in result.robots)
    print(f"{scenario.name}: {arrived}/{len(result.robots)} robots arrived, "
          f"stopped at t = {result.end_time_s:.2f} s ({result.stop_reason}); "
          f"min separation {result.safety.min_separation_m:.3f} m, "
          f"{len(result.safety.collisions)} collisions; wall {result.wall_s:.1f} s; outputs in {args.out}")
    return 0 if arrived == len(result.robots) else 1


def _progress(robots: int, max_time: float):
    """A tqdm bar over simulated time, showing robots arrived (stderr)."""
    from tqdm import tqdm
    bar = tqdm(total=round(max_time, 2), unit="sim s", file=sys.stderr, dynamic_ncols=True,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} sim s [{elapsed}<{remaining}{postfix}]")
    state = {"arrived": -1}

    def update(now: float, arrived: int) -> None:
        bar.update(round(now, 2) - bar.n)
        if arrived != state["arrived"]:
            state["arrived"] = arrived
            bar.set_postfix_str(f"arrived {arrived}/{robots}")
    return bar, update
