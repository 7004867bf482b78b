"""Fill the jit cache for a local planner configuration, so nodes start in seconds.

``python -m ommp_ros1.local_planner.precompile [--config config/local_planner.yaml]``
compiles the NLP of every slot bucket for the configured solver, both with map
half-planes (the nodes') and without (open space: tests, benchmarks), into
``solver.cache_dir`` (default ``~/.cache/ommp_ros1``). A library already in
the cache is reused; its name is a hash of the NLP itself and the solver's
options, so a changed formulation compiles anew rather than loading stale code,
while a setting the code does not depend on (trigger, priority rules, time limit)
keeps the library.
"""
from __future__ import annotations

import argparse
import logging
import time
from typing import List, Optional

import numpy as np

from ..config import from_dict, load_yaml
from ..gridmap import GridMap
from .config import LocalPlannerConfig
from .solvers import cache_dir
from .planner import LocalPlanner

LOG = logging.getLogger(__name__)


def main(argv: Optional[List[str]] = None) -> int:
    """Compile (or find cached) every NLP the configuration needs; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", help="local planner YAML (default: the built-in defaults)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    config = from_dict(LocalPlannerConfig, load_yaml(args.config) if args.config else {}, "local_planner")
    tiny = GridMap(np.zeros((4, 4), dtype=np.int8), 1.0, source="<precompile>")
    for gridmap in (tiny, None):
        start = time.perf_counter()
        LocalPlanner(config, gridmap, "precompile").prepare()
        LOG.info("%s map: ready in %.1f s (cache %s)", "with" if gridmap else "without",
                 time.perf_counter() - start, cache_dir(config))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
