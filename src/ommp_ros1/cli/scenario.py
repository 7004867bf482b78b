"""``scenario list | show | generate``: the shipped scenarios and any map + robots pair."""
from __future__ import annotations

import argparse

from .. import scenario as sc
from ._common import add_scenario_arguments

HELP = "list, draw or regenerate scenarios (maps with robots' starts and goals)"


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``list``, ``show`` and ``generate`` actions."""
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    actions.add_parser("list", help="list the shipped scenarios")
    show = actions.add_parser("show", help="draw a scenario to PNG and print its map summary")
    add_scenario_arguments(show, positional=True)
    show.add_argument("--out", required=True, help="PNG file to write")
    gen = actions.add_parser("generate", help="regenerate the shipped maps and robots files")
    gen.add_argument("--out", required=True, help="folder to write NAME.yaml/.png/_robots.yaml to")


def run(args: argparse.Namespace) -> int:
    """Run the chosen action."""
    if args.action == "list":
        return _list()
    if args.action == "generate":
        from ..scenario_gen import generate
        for path in generate(args.out):
            print(path)
        return 0
    scenario = sc.from_args(args)
    from ..plotting import scenario_figure
    path = scenario_figure(scenario, args.out)
    summary = sc.describe(scenario)
    print(f"{summary['scenario']}: map {summary['map']}")
    print(f"  size {summary['size_px'][0]} x {summary['size_px'][1]} px = "
          f"{summary['size_m'][0]:g} m x {summary['size_m'][1]:g} m at {summary['resolution_m']:g} m/px")
    print(f"  free space {100 * summary['free_share']:.1f} %, {summary['robots']} robots "
          f"of radius {summary['robot_radius_m']:g} m")
    print(f"  drawn to {path}")
    return 0


def _list() -> int:
    for name in sc.SHIPPED:
        map_path, robots_path = sc.shipped_paths(name)
        info = sc.load_yaml(robots_path) if robots_path.exists() else {}
        count = len(info.get("robots", [])) if isinstance(info, dict) else 0
        print(f"{name:14s} {count:3d} robots  {info.get('description', '')}")
    return 0
