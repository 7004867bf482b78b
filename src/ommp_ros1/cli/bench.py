"""``bench NAME``: run one of the package's benchmarks (modules of ``ommp_ros1.bench``)."""
from __future__ import annotations

import argparse
import importlib
import pkgutil

from .. import bench as _bench

HELP = "run a benchmark and print its figures (see `bench --help`)"


def _modules():
    for info in sorted(pkgutil.iter_modules(_bench.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            yield info.name, importlib.import_module(f"{_bench.__name__}.{info.name}")


def register(parser: argparse.ArgumentParser) -> None:
    """Add one sub-command per benchmark module."""
    names = parser.add_subparsers(dest="bench", metavar="NAME")
    names.required = True
    for name, module in _modules():
        sub = names.add_parser(name, help=module.HELP, description=module.HELP)
        module.register(sub)
        sub.set_defaults(bench_run=module.run)


def run(args: argparse.Namespace) -> int:
    """Run the chosen benchmark."""
    return int(args.bench_run(args) or 0)
