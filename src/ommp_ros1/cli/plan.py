"""``plan``: global paths (AGS + NURBS) for every robot of a scenario, written as JSON.

The JSON file holds ``scenario``, ``map`` (the map file), ``robot_radius`` [m],
``robots`` (``id``, ``start``/``goal`` as [x, y, yaw], the fitted ``path`` as
[[x, y], ...] at <= 0.05 m spacing, ``length_m``), ``timing_s`` (``ags``, ``fit``
summed over robots, ``total`` wall time) and ``errors`` (robots that could not be
planned, each with ``id``, ``error``, ``cell``). Every robot is planned even when
another fails; the command then exits with status 2, naming each failed robot and
its cell on stderr.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Union

from ..config import from_dict, load_yaml
from ..errors import ConfigError, PlannerError
from ..global_planner import GlobalPath, GlobalPlanner, GlobalPlannerConfig
from ..scenario import Scenario, from_args
from ._common import add_scenario_arguments

HELP = "plan every robot's global path (AGS + NURBS) and write them as JSON (and a PNG)"


def register(parser: argparse.ArgumentParser) -> None:
    """Add scenario selection, ``--order``, ``--config``, ``--out`` and ``--png``."""
    add_scenario_arguments(parser)
    parser.add_argument("--order", type=int, default=None, help="AGS order (default: config, 4)")
    parser.add_argument("--config", default=None,
                        help="global planner YAML (default: the built-in defaults)")
    parser.add_argument("--out", required=True, help="JSON file to write")
    parser.add_argument("--png", default=None, help="also draw every order's path and the curves")


def load_config(path: Optional[str], scenario: Scenario, order: Optional[int]) -> GlobalPlannerConfig:
    """The planner config from ``path`` (or defaults), with the scenario's radius and ``order``.

    Raises:
        ConfigError: a bad file or value (``--order 0`` included).
    """
    data = {} if path is None else load_yaml(path)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: expected a mapping of global planner parameters")
    data = dict(data, robot_radius_m=scenario.robot_radius)
    if order is not None:
        data["ags"] = dict(data.get("ags") or {}, order=order)
    return from_dict(GlobalPlannerConfig, data, path or "global_planner")


def run(args: argparse.Namespace) -> int:
    """Plan, write the JSON (and PNG); 2 if any robot failed, else 0."""
    scenario = from_args(args)
    cfg = load_config(args.config, scenario, args.order)
    t0 = time.perf_counter()
    planner = GlobalPlanner(scenario.map, cfg)
    results = planner.plan_fleet(scenario.robots)
    total = time.perf_counter() - t0
    doc = _document(scenario, results, total)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc))
    print(f"{len(doc['robots'])}/{len(results)} robots planned in {total:.3f} s "
          f"(AGS {doc['timing_s']['ags']:.3f} s, fit {doc['timing_s']['fit']:.3f} s) -> {out}")
    if args.png:
        from ..plotting import draw_robots, map_axes, robot_colours, save
        fig, ax = map_axes(scenario.map, f"{scenario.name}: global paths, AGS order {cfg.ags.order}")
        colours = robot_colours(len(scenario.robots))
        for colour, robot in zip(colours, scenario.robots):
            path = results[str(robot.id)]
            if isinstance(path, GlobalPath):
                for k, xy in enumerate(path.orders):
                    ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=0.6, alpha=0.35 + 0.1 * k, ls=":")
                ax.plot(path.xy[:, 0], path.xy[:, 1], color=colour, lw=1.6)
        draw_robots(ax, scenario, labels=len(scenario.robots) <= 64)
        print(f"drawn to {save(fig, args.png)}")
    for error in doc["errors"]:
        print(f"error: {error['error']}", file=sys.stderr)
    return 2 if doc["errors"] else 0


def _document(scenario: Scenario, results: Dict[str, Union[GlobalPath, PlannerError]],
              total: float) -> dict:
    robots: List[dict] = []
    errors: List[dict] = []
    for spec in scenario.robots:
        result = results[str(spec.id)]
        if isinstance(result, GlobalPath):
            robots.append({"id": spec.id, "start": list(spec.start), "goal": list(spec.goal),
                           "path": result.xy.round(4).tolist(), "length_m": round(result.length_m, 4)})
        else:
            errors.append({"id": spec.id, "error": str(result), "cell": list(result.cell)})
    paths = [r for r in results.values() if isinstance(r, GlobalPath)]
    return {"scenario": scenario.name, "map": scenario.map_path, "robot_radius": scenario.robot_radius,
            "robots": robots,
            "timing_s": {"ags": round(sum(p.ags_s for p in paths), 6),
                         "fit": round(sum(p.fit_s for p in paths), 6), "total": round(total, 6)},
            "errors": errors}
