"""Candidate compiled grid searches on one map, for ``bench global --libraries``.

Each candidate finds a path between the cells of every robot's start and goal on
the planner's configuration space; printed are the median time per search [ms]
and the mean path length [m] (octile-optimal is the shortest possible), plus what
each library can express: octile step costs and no corner cutting. Libraries that
are not installed are reported as such, never faked.
"""
from __future__ import annotations

import statistics
import time
from typing import Callable, Dict, List, Tuple

import numpy as np

from ..global_planner.octile_graph import octile_graph

Cell = Tuple[int, int]


def _tcod(free: np.ndarray) -> Callable[[Cell, Cell], np.ndarray]:
    from ..global_planner.ags import GridSearch
    grid = GridSearch(free)
    return grid.search


def _pyastar2d(free: np.ndarray) -> Callable[[Cell, Cell], np.ndarray]:
    import pyastar2d
    weights = np.where(free, 1.0, np.inf).astype(np.float32)
    return lambda s, g: pyastar2d.astar_path(weights, s, g, allow_diagonal=True)


def _skimage(free: np.ndarray) -> Callable[[Cell, Cell], np.ndarray]:
    from skimage.graph import MCP_Geometric
    costs = np.where(free, 1.0, np.inf)

    def search(s: Cell, g: Cell) -> np.ndarray:
        mcp = MCP_Geometric(costs, fully_connected=True)
        mcp.find_costs([s], [g])
        return np.array(mcp.traceback(g))
    return search


def _csgraph(free: np.ndarray) -> Callable[[Cell, Cell], np.ndarray]:
    from scipy.sparse.csgraph import dijkstra
    h, w = free.shape
    graph = octile_graph(free)

    def search(s: Cell, g: Cell) -> np.ndarray:
        _, pred = dijkstra(graph, indices=s[0] * w + s[1], return_predecessors=True)
        node, out = g[0] * w + g[1], []
        while node >= 0:
            out.append(divmod(node, w))
            node = pred[node]
        return np.array(out[::-1])
    return search


CANDIDATES = [
    ("python-tcod Pathfinder (CustomGraph)", "tcod", _tcod, "octile 29/41, no corner cutting (edge conditions), A*"),
    ("pyastar2d", "pyastar2d", _pyastar2d, "diagonal step costs 1 (Chebyshev), cuts corners, A*"),
    ("scikit-image MCP_Geometric", "skimage", _skimage, "octile, cuts corners, Dijkstra to the goal"),
    ("scipy.sparse.csgraph dijkstra", "scipy", _csgraph, "octile, no corner cutting, full-grid Dijkstra"),
]


def compare(scenario, runs: int = 3) -> Dict[str, dict]:
    """Time every installed candidate on ``scenario``'s robots; print and return the figures."""
    from ..global_planner import GlobalPlanner, GlobalPlannerConfig
    from ..global_planner.ags import octile_length
    planner = GlobalPlanner(scenario.map, GlobalPlannerConfig(robot_radius_m=scenario.robot_radius))
    pairs = [(planner.cell_of(r.id, "start", r.start), planner.cell_of(r.id, "goal", r.goal))
             for r in scenario.robots]
    res = scenario.map.resolution
    out: Dict[str, dict] = {}
    print(f"grid search candidates on {scenario.name} ({len(pairs)} searches, full grid "
          f"{planner.free.shape[1]} x {planner.free.shape[0]}):")
    for label, module, build, note in CANDIDATES:
        try:
            search = build(planner.free)
        except ImportError:
            print(f"  {label:38s} not installed")
            out[label] = {"installed": False}
            continue
        per_run: List[float] = []
        lengths: List[float] = []
        for _ in range(runs):
            t0 = time.perf_counter()
            lengths = [octile_length(np.asarray(search(s, g))) * res for s, g in pairs]
            per_run.append((time.perf_counter() - t0) / len(pairs))
        ms = 1e3 * statistics.median(per_run)
        out[label] = {"installed": True, "ms_per_search": ms, "mean_length_m": float(np.mean(lengths)),
                      "note": note}
        print(f"  {label:38s} {ms:8.2f} ms/search  mean length {np.mean(lengths):7.3f} m  ({note})")
    return out
