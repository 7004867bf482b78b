"""``bench global``: the paper's Table 3 (global planner computation time), and more.

Rows: 1, 4, 8, ..., 32 robots of the ``warehouse`` scenario (500 x 300 px at
0.05 m), then 64 robots of ``warehouse_64`` and 128 agents of MovingAI
``warehouse-10-20-10-2-1`` (``random-1`` scenario, 1 m cells at 0.1 m px); the
first 32 of those agents are timed too, so growth with the robot count is also
measured on one map (the 128/32 ratio across maps mixes in longer paths). Each
row gives the median over ``--runs`` runs of the AGS time and the fitting time
(summed over robots), of the total wall time of ``GlobalPlanner.plan_fleet`` and
of the process CPU time it took (less disturbed by other load on a shared machine);
the planner (configuration space) is built once per map, as the node does, and
its build time is printed apart. After the timed runs each row also gives every
AGS order's clearance and the fitted curves' (exact, by ``GridMap.clearance_at``
on every path point): the fleet's minimum (its narrowest spot) and the mean of
each robot's minimum; and the process's peak RSS.

The largest warehouse fleet is also planned with 1 and 2 threads in interleaved
runs (the A* releases the GIL). ``--tables`` times the distance table (Gram form) against scipy's cKDTree for
growing fleets; ``--libraries`` times the candidate compiled grid searches on
the warehouse map. ``--json FILE`` writes every figure printed.

The module is named ``global`` so that the sub-command reads ``bench global``;
being a keyword, it is imported only through importlib (as the bench verb does).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import time
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

HELP = "the paper's Table 3: AGS, fitting and total planning time for 1-32, 64 and 128 robots"

PAPER_TABLE3 = {1: (0.0934, 0.0002, 0.0936), 4: (0.3358, 0.0199, 0.3557), 8: (0.5763, 0.0351, 0.6114),
                12: (0.7550, 0.0500, 0.8050), 16: (0.9131, 0.0648, 0.9778), 20: (1.0576, 0.0794, 1.1370),
                24: (1.2515, 0.0958, 1.3473), 28: (1.5066, 0.1148, 1.6214), 32: (1.8154, 0.1371, 1.9526)}
MOVINGAI_MAP = "warehouse-10-20-10-2-1"


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench global``."""
    parser.add_argument("--runs", type=int, default=5, help="timed runs per row (default 5)")
    parser.add_argument("--counts", default="1,4,8,12,16,20,24,28,32",
                        help="warehouse robot counts (default the paper's 1,4,...,32)")
    parser.add_argument("--no-large", action="store_true", help="skip the 64 and 128 robot rows")
    parser.add_argument("--movingai", default=None,
                        help="folder with maps/ and scen/ of the MovingAI benchmark "
                             "(default $OMMP_ROS1_MOVINGAI or ../shared/benchmarks/movingai)")
    parser.add_argument("--config", default=None, help="global planner YAML (default: built-in defaults)")
    parser.add_argument("--coarsen", type=int, default=None, help="override ags.coarsen")
    parser.add_argument("--workers", type=int, default=None, help="override workers")
    parser.add_argument("--tables", action="store_true", help="also time distance table vs cKDTree")
    parser.add_argument("--libraries", action="store_true", help="also time candidate A* libraries")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON")


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print its figures."""
    from ..scenario import load_named
    figures: Dict[str, object] = {"rows": []}
    rows: List[dict] = figures["rows"]  # type: ignore[assignment]
    warehouse = load_named("warehouse")
    counts = [int(c) for c in args.counts.split(",") if c.strip()]
    load = os.getloadavg()
    figures["load_average_before"] = load
    print(f"bench global: median of {args.runs} runs; AGS and fit summed over robots, total = wall time "
          f"(load average {load[0]:.2f} on {os.cpu_count()} CPUs before the runs)")
    print(f"{'map':24s} {'robots':>6s} {'AGS s':>8s} {'fit s':>8s} {'total s':>8s} {'CPU s':>8s} {'paper total':>11s}"
          f"  {'clearance per order / curve [m]: fleet min, mean of robot mins'}")
    planner = _planner(warehouse, args, figures, "warehouse")
    for n in counts:
        rows.append(_row(planner, warehouse.first(n), args.runs, "warehouse"))
    if counts and planner.config.workers == 1:
        figures["threads"] = _threads(planner, warehouse.first(max(counts)), args.runs)
    if not args.no_large:
        large = load_named("warehouse_64")
        rows.append(_row(_planner(large, args, figures, "warehouse_64"), large, args.runs, "warehouse_64"))
        movingai = _movingai(args)
        if movingai is None:
            print(f"  (MovingAI {MOVINGAI_MAP} not found: pass --movingai DIR; 128-robot row skipped)")
        else:
            planner = _planner(movingai, args, figures, MOVINGAI_MAP)
            same_map = _row(planner, movingai.first(32), args.runs, MOVINGAI_MAP)
            rows.append(_row(planner, movingai, args.runs, MOVINGAI_MAP))
            figures["movingai_32"] = same_map
            ratio = rows[-1]["cpu_s"] / same_map["cpu_s"]
            figures["ratio_128_to_32_same_map_cpu"] = ratio
            print(f"same map, 128 vs its first 32 agents: {ratio:.2f} x the CPU time (linear: 4)")
    _ratios(rows, figures)
    figures["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak RSS of this process: {figures['peak_rss_mb']:.0f} MB (target <= 500 MB)")
    if args.tables:
        figures["tables"] = _tables()
    if args.libraries:
        figures["libraries"] = _libraries(warehouse)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(figures, indent=1))
        print(f"figures written to {args.json}")
    return 0


def _planner(scenario, args: argparse.Namespace, figures: dict, label: str):
    from ..cli.plan import load_config
    from ..config import from_dict, to_dict
    from ..global_planner import GlobalPlanner, GlobalPlannerConfig
    cfg = to_dict(load_config(args.config, scenario, None))
    if args.coarsen is not None:
        cfg["ags"]["coarsen"] = args.coarsen
    if args.workers is not None:
        cfg["workers"] = args.workers
    config = from_dict(GlobalPlannerConfig, cfg, "bench global")
    t0 = time.perf_counter()
    planner = GlobalPlanner(scenario.map, config)
    figures.setdefault("build_s", {})[label] = time.perf_counter() - t0
    figures["config"] = cfg
    print(f"  {label}: {scenario.map.width} x {scenario.map.height} px at {scenario.map.resolution:g} m, "
          f"planner built in {figures['build_s'][label]:.3f} s (coarsen {config.ags.coarsen}, "
          f"workers {config.workers}, order {config.ags.order})")
    return planner


def _row(planner, scenario, runs: int, label: str) -> dict:
    from ..global_planner import GlobalPath
    ags, fit, total, cpu = [], [], [], []
    results: dict = {}
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        results = planner.plan_fleet(scenario.robots)
        total.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        paths = [r for r in results.values() if isinstance(r, GlobalPath)]
        ags.append(sum(p.ags_s for p in paths))
        fit.append(sum(p.fit_s for p in paths))
    paths = [r for r in results.values() if isinstance(r, GlobalPath)]
    failed = {k: str(v) for k, v in results.items() if not isinstance(v, GlobalPath)}
    clear, typical = _clearances(scenario.map, paths, planner.config.robot_radius_m)
    row = {"map": label, "robots": len(scenario.robots), "planned": len(paths),
           "ags_s": statistics.median(ags), "fit_s": statistics.median(fit),
           "total_s": statistics.median(total), "total_runs_s": total,
           "cpu_s": statistics.median(cpu),
           "min_clearance_per_order_m": clear[:-1], "min_clearance_curve_m": clear[-1],
           "mean_robot_min_clearance_per_order_m": typical[:-1],
           "mean_robot_min_clearance_curve_m": typical[-1],
           "failed": failed}
    paper = PAPER_TABLE3.get(row["robots"]) if label == "warehouse" else None
    print(f"{label:24s} {row['robots']:6d} {row['ags_s']:8.4f} {row['fit_s']:8.4f} {row['total_s']:8.4f} "
          f"{row['cpu_s']:8.4f} "
          f"{(f'{paper[2]:.4f}' if paper else '-'):>11s}  "
          + " ".join(f"{c:.3f}" for c in clear[:-1]) + f" / {clear[-1]:.3f}"
          + "   mean " + " ".join(f"{c:.3f}" for c in typical[:-1]) + f" / {typical[-1]:.3f}")
    for rid, err in failed.items():
        print(f"    not planned: {err}")
    return row


def _threads(planner, scenario, runs: int) -> dict:
    """Wall time of the same fleet with 1 and 2 planning threads, interleaved runs."""
    from ..global_planner import GlobalPlanner
    two = GlobalPlanner(scenario.map, replace(planner.config, workers=2))
    times: Dict[int, List[float]] = {1: [], 2: []}
    for _ in range(runs):
        for workers, p in ((1, planner), (2, two)):
            t0 = time.perf_counter()
            p.plan_fleet(scenario.robots)
            times[workers].append(time.perf_counter() - t0)
    one_s, two_s = statistics.median(times[1]), statistics.median(times[2])
    print(f"{len(scenario.robots)} warehouse robots, same run: 1 thread {one_s:.4f} s, 2 threads "
          f"{two_s:.4f} s ({one_s / two_s:.2f} x)")
    return {"one_thread_s": one_s, "two_threads_s": two_s, "speedup": one_s / two_s}


def _clearances(grid_map, paths, radius: float) -> Tuple[List[float], List[float]]:
    """Exact clearance [m] per AGS order and for the fitted curves (last entry).

    Returns the smallest over all robots (the fleet's narrowest spot) and the mean
    over robots of each robot's smallest (where the orders' corridor shows).
    """
    if not paths:
        return [float("nan")], [float("nan")]
    limit = radius + 1.0

    def lowest(xy) -> float:
        return min(grid_map.clearance_at(float(x), float(y), limit) for x, y in xy)

    per_robot = np.array([[lowest(p.orders[k][1:-1] if len(p.orders[k]) > 2 else p.xy)
                           for k in range(len(p.orders))] + [lowest(p.xy)] for p in paths])
    return per_robot.min(axis=0).tolist(), per_robot.mean(axis=0).tolist()


def _movingai(args: argparse.Namespace):
    from ..scenario import load_movingai
    folder = args.movingai or os.environ.get("OMMP_ROS1_MOVINGAI") or str(
        Path(__file__).resolve().parents[3].parent / "shared" / "benchmarks" / "movingai")
    map_path = Path(folder) / "maps" / f"{MOVINGAI_MAP}.map"
    scen_path = Path(folder) / "scen" / f"{MOVINGAI_MAP}-random-1.scen"
    if not (map_path.is_file() and scen_path.is_file()):
        return None
    return load_movingai(map_path, scen_path, 1.0, 128)


def _ratios(rows: List[dict], figures: dict) -> None:
    by_count = {r["robots"]: (r["total_s"], r["cpu_s"]) for r in rows}
    if 32 in by_count:
        for n in (64, 128):
            if n in by_count:
                wall, cpu = by_count[n][0] / by_count[32][0], by_count[n][1] / by_count[32][1]
                figures[f"ratio_{n}_to_32"] = {"wall": wall, "cpu": cpu}
                print(f"total({n}) / total(32) = {wall:.2f} wall, {cpu:.2f} CPU (target for 128: <= 4.5)")


def _tables() -> dict:
    """Median time [ms] of the Gram table + neighbour sets vs cKDTree, R = 1.5 m, 25 x 15 m-dense fleets."""
    from ..global_planner.distance_table import neighbour_sets
    out = {}
    print(f"distance table vs cKDTree (R = 1.5 m, one robot per 4 m^2): {'robots':>7s} {'table ms':>9s} {'kdtree ms':>9s}")
    rng = np.random.default_rng(1)
    for m in (8, 32, 128, 512, 2048):
        side = math.sqrt(4.0 * m)
        xy = rng.uniform(0, side, size=(m, 2))
        times = {}
        for method in ("table", "kdtree"):
            reps = []
            for _ in range(7):
                t0 = time.perf_counter()
                neighbour_sets(xy, 1.5, method)
                reps.append(time.perf_counter() - t0)
            times[method] = 1e3 * statistics.median(reps)
        out[m] = times
        print(f"{'':56s} {m:7d} {times['table']:9.3f} {times['kdtree']:9.3f}")
    return out


def _libraries(scenario) -> dict:
    """Median ms per search of the candidate grid searches, 32 warehouse start/goal pairs."""
    from ._search_libs import compare
    return compare(scenario)
