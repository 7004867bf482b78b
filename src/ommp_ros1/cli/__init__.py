"""The ROS-free command line: ``python -m ommp_ros1 VERB ...``.

Each verb is a module of this package that defines ``HELP`` (one line),
``register(parser)`` to add its arguments, and ``run(args) -> int``. Verbs are
discovered, so adding one is adding a module. Errors of the package's own
types end the command with a message and exit status 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from typing import List, Optional

from ..errors import OmmpError


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with one sub-command per verb module."""
    parser = argparse.ArgumentParser(
        prog="python -m ommp_ros1",
        description="OM-MP multi-robot planning for differential-drive fleets (ROS-free tools).",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log at DEBUG level")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB")
    verbs.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        sub = verbs.add_parser(info.name, help=module.HELP, description=module.HELP)
        module.register(sub)
        sub.set_defaults(run=module.run)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Parse ``argv`` and run the chosen verb; return the exit status."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not args.verbose:  # matplotlib's INFO lines (font cache, writers) read like steps of ours
        logging.getLogger("matplotlib").setLevel(logging.WARNING)
    try:
        return int(args.run(args) or 0)
    except OmmpError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
