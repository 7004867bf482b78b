"""Shared by ``bench sim`` and ``bench deadlock``: run one case, return its figures, print a table."""
from __future__ import annotations

import json
import logging
import resource
import statistics
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ..scenario import Scenario
from ..sim.config import SimConfig
from ..sim.fleet import Fleet
from ..sim.metrics import build_summary, figures


def quiet() -> None:
    """Keep the per-solve warnings of the planners out of a benchmark's printout."""
    logging.getLogger("ommp_ros1").setLevel(logging.ERROR)


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far [MB] (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def cpu_s() -> float:
    """CPU time [s] of this process and of its finished children (the simulator's workers)."""
    return sum(getattr(resource.getrusage(who), f) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
               for f in ("ru_utime", "ru_stime"))


def add_local_config_option(parser) -> None:
    """``--local-config YAML``: the local planner parameters to A/B a change against the shipped ones."""
    parser.add_argument("--local-config", metavar="YAML", default=None,
                        help="local planner parameters instead of config/local_planner.yaml (to A/B a change)")


def planners_for(args) -> Tuple[Any, Any]:
    """The shipped (global, local) configurations, the local one from ``--local-config`` if given;
    read once per benchmark, so every run of it uses the same parameters."""
    from ..config import from_dict, load_yaml
    from ..local_planner import LocalPlannerConfig
    from ..sim.run import shipped_configs
    planners = shipped_configs()
    if args.local_config:
        planners = (planners[0], from_dict(LocalPlannerConfig, load_yaml(args.local_config), args.local_config))
    return planners


def run_case(scenario: Scenario, config: SimConfig, out_dir: Optional[Path] = None,
             planners: Optional[Tuple[Any, Any]] = None) -> Dict[str, Any]:
    """Simulate once (no plots) with the planners' configurations (default: the shipped ones).

    Pass ``planners`` = ``shipped_configs()`` read once per benchmark, so every case of
    one run uses the same parameters even if config/*.yaml changes meanwhile.
    Returns the summary's figures plus the extra ones of ``metrics.figures``.
    """
    from ..sim.run import shipped_configs, simulate
    gcfg, lcfg = planners or shipped_configs()
    cpu0, wall0 = cpu_s(), time.perf_counter()
    if out_dir is not None:
        result = simulate(scenario, config, out_dir, plots=False, global_config=gcfg, local_config=lcfg)
    else:
        result = Fleet(scenario, config, gcfg, lcfg).run()
    total_wall = time.perf_counter() - wall0
    summary = build_summary(result)
    out = {k: summary[k] for k in ("makespan_s", "sum_of_arrival_s", "min_separation_m", "collisions",
                                   "deadlock", "solve_ms", "fallbacks", "stop_reason")}
    out.update(figures(result))
    out["realtime_factor"] = round(result.end_time_s / result.wall_s, 4) if result.wall_s > 0 else None
    # wall / simulated (target <= 1), and the CPU it took, which other load on the machine does not change
    out["wall_over_simulated"] = ratio(result.wall_s, result.end_time_s)
    out["setup_s"] = round(total_wall - result.wall_s, 2)  # building the fleet: planners, solvers, workers
    out["cpu_over_simulated"] = ratio(cpu_s() - cpu0, result.end_time_s)
    # ... and the wall time it would take with a free core per process (from CPU times, Fleet.run)
    out["free_cores_wall_over_simulated"] = ratio(result.free_cores_wall_s, result.end_time_s)
    out["workers"] = result.workers
    # this process's peak plus each worker's: the most the run can have held at once
    out["peak_rss_mb"] = round(peak_rss_mb() + sum(result.worker_peak_rss_mb), 1)
    return out


def with_config(config: SimConfig, **changes: Any) -> SimConfig:
    """``config`` with some fields replaced (validated again)."""
    out = replace(config, **changes)
    out.validate()
    return out


def median(values: Sequence[Optional[float]]) -> Optional[float]:
    """Median of the values that are not None (None if there are none)."""
    known = [v for v in values if v is not None]
    return round(statistics.median(known), 4) if known else None


def over_seeds(runs: List[Dict[str, Any]]) -> Dict[str, Any]:
    """Rates and medians over runs of one case with different seeds (each a dict with at least
    arrived, robots, deadlock, collisions, obstacle_contacts, makespan_s, wall_s); the runs are kept
    under "seeds". Medians of figures a run may lack (makespan: not all arrived) are over the runs
    that have them."""
    n = len(runs)
    robots = sum(r["robots"] for r in runs)
    return {"runs": n,
            "arrival_rate": round(sum(r["arrived"] for r in runs) / robots, 4),
            "complete_rate": round(sum(r["arrived"] == r["robots"] for r in runs) / n, 4),
            "deadlock_rate": round(sum(r["deadlock"] is not None for r in runs) / n, 4),
            "collision_runs": sum(r["collisions"] > 0 for r in runs),
            "contact_runs": sum(r["obstacle_contacts"] > 0 for r in runs),
            "median_makespan_s": median([r["makespan_s"] for r in runs]),
            "median_wall_s": median([r["wall_s"] for r in runs]),
            "seeds": runs}


def ratio(a: Optional[float], b: Optional[float]) -> Optional[float]:
    """a / b, or None when either is unknown or b is 0."""
    if a is None or b is None or b == 0:
        return None
    return round(a / b, 4)


def table(rows: List[Dict[str, Any]], columns: Sequence[str]) -> str:
    """A fixed-width text table of ``rows`` (one dict each) over ``columns``."""
    def cell(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
        return str(v)
    grid = [[str(c) for c in columns]] + [[cell(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(line[i]) for line in grid) for i in range(len(columns))]
    return "\n".join("  ".join(v.rjust(w) for v, w in zip(line, widths)) for line in grid)


def write_json(path: Optional[str], doc: Any) -> None:
    """Write ``doc`` to ``path`` (folders created) when a path is given."""
    if not path:
        return
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"figures written to {target}")
