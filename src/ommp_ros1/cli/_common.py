"""Argument groups shared by several verbs (scenario selection)."""
from __future__ import annotations

import argparse


def add_scenario_arguments(parser: argparse.ArgumentParser, positional: bool = False) -> None:
    """Add ``NAME | --map M.yaml --robots R.yaml | --map X.map --scen X.scen [--cell C]``.

    Use :func:`ommp_ros1.scenario.from_args` to turn the parsed values into a
    ``Scenario``.
    """
    if positional:
        parser.add_argument("name", nargs="?", help="a shipped scenario (see `scenario list`)")
    else:
        parser.add_argument("--scenario", dest="name", help="a shipped scenario (see `scenario list`)")
    parser.add_argument("--map", help="map_server YAML, or a MovingAI .map file")
    parser.add_argument("--robots", help="robots YAML (with a map_server map)")
    parser.add_argument("--scen", help="MovingAI .scen file (with a .map)")
    parser.add_argument("--cell", type=float, default=1.0,
                        help="MovingAI cell size [m] (default 1.0)")
    parser.add_argument("--robots-count", type=int, default=None,
                        help="use only the first N robots")
