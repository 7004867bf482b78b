"""``report BAG --out DIR``: a recorded run's trajectories.csv, summary.json and plots (no ROS needed)."""
from __future__ import annotations

import argparse
import json

from ._common import add_scenario_arguments

HELP = "turn a fleet's rosbag into the simulator's trajectories.csv, summary.json and plots"


def register(parser: argparse.ArgumentParser) -> None:
    """Add BAG, --out, --ns, --no-plots and the optional scenario arguments."""
    parser.add_argument("bag", help="ROS 1 bag recorded from a fleet (fleet.launch record:=true)")
    parser.add_argument("--out", required=True, help="folder to write the report to")
    parser.add_argument("--ns", default=None,
                        help="the fleet's namespace when the bag holds several (e.g. /fleet_a)")
    parser.add_argument("--no-plots", action="store_true", help="write only the CSV and the JSON")
    add_scenario_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Write the report and print its summary."""
    from ..report import write_report
    from ..scenario import from_args
    scenario = from_args(args) if (args.name or args.map or args.robots or args.scen) else None
    summary = write_report(args.bag, args.out, ns=args.ns, scenario=scenario, plots=not args.no_plots)
    arrived = sum(1 for r in summary["robots"] if r["reached"])
    print(json.dumps({k: summary[k] for k in ("scenario", "makespan_s", "sum_of_arrival_s",
                                              "min_separation_m", "collisions", "deadlock")}))
    motion = [r["rate_0x111_hz"] for r in summary["bus_rates"].values() if "rate_0x111_hz" in r]
    if motion:
        print(f"0x111 command stream (median per driver): {min(motion):.1f} to {max(motion):.1f} Hz")
    print(f"{arrived}/{len(summary['robots'])} robots arrived; report in {args.out} "
          f"({summary['report_s']:.1f} s)")
    return 0
