"""One simulator run with its outputs: what ``python -m ommp_ros1 sim`` does, callable from code.

``simulate(scenario, config, out_dir)`` runs the fleet, streams
``trajectories.csv``, writes ``summary.json`` and ``events.json`` (also when the run stops early:
deadlock, error, Ctrl-C) and, if asked, the plots and the animation.
"""
from __future__ import annotations

import logging
import os
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from ..config import from_dict, load_yaml
from ..geometry import Pose2D
from ..global_planner import GlobalPlannerConfig
from ..local_planner import LocalPlannerConfig
from ..scenario import Scenario, validate
from .config import SimConfig
from .fleet import Fleet, SimResult
from .metrics import build_summary
from .output import TrajectoryWriter, prepare, write_events, write_summary

LOG = logging.getLogger(__name__)
PERTURB_M = 0.05  # largest start offset of --seed runs [m]
PERTURB_RAD = 0.1  # largest start heading offset [rad]


def perturbed(scenario: Scenario, seed: Optional[int], offset_m: float = PERTURB_M,
              yaw_rad: float = PERTURB_RAD) -> Scenario:
    """The scenario with every start moved by at most ``offset_m`` and turned by ``yaw_rad``.

    Seed None leaves it as is. The offsets are drawn from numpy's default
    generator seeded with ``seed``, so a seed names one run exactly. The result
    is validated again (a start pushed into an obstacle is an error).
    """
    if seed is None:
        return scenario
    rng = np.random.default_rng(seed)
    robots = []
    for robot in scenario.robots:
        dx, dy = rng.uniform(-offset_m, offset_m, size=2)
        dyaw = rng.uniform(-yaw_rad, yaw_rad)
        start = Pose2D(robot.start.x + dx, robot.start.y + dy, robot.start.yaw + dyaw)
        robots.append(replace(robot, start=start))
    out = replace(scenario, robots=tuple(robots))
    validate(out)
    return out


def config_dir() -> Optional[Path]:
    """The package's ``config/`` folder (source tree or installed share/ommp_ros1), if found."""
    env = os.environ.get("OMMP_ROS1_CONFIG")
    candidates = [Path(env)] if env else []
    candidates.append(Path(__file__).resolve().parents[3] / "config")
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / "ommp_ros1" / "config")
    return next((c for c in candidates if (c / "global_planner.yaml").is_file()), None)


def with_one_way(config: GlobalPlannerConfig) -> GlobalPlannerConfig:
    """``config`` with one-way narrow corridors (``global_planner/one_way.py``)."""
    return replace(config, one_way=replace(config.one_way, enabled=True))


def shipped_configs() -> Tuple[GlobalPlannerConfig, LocalPlannerConfig]:
    """The planners' configurations the nodes load (``config/*.yaml``), else the built-in defaults."""
    folder = config_dir()
    if folder is None:
        LOG.warning("no config/ folder found; the planners run with their built-in defaults")
        return GlobalPlannerConfig(), LocalPlannerConfig()
    g = from_dict(GlobalPlannerConfig, load_yaml(folder / "global_planner.yaml"), "global_planner")
    lp = folder / "local_planner.yaml"
    loc = from_dict(LocalPlannerConfig, load_yaml(lp), "local_planner") if lp.is_file() else LocalPlannerConfig()
    return g, loc


def simulate(scenario: Scenario, config: SimConfig, out_dir: str | Path, plots: bool = True,
             on_cycle: Optional[Callable[[float, int], None]] = None,
             global_config: Optional[GlobalPlannerConfig] = None,
             local_config: Optional[LocalPlannerConfig] = None) -> SimResult:
    """Run ``scenario`` and write its outputs to ``out_dir`` (see module doc).

    The planners' configurations default to the built-in ones (the paper's values);
    the CLI passes ``shipped_configs()``, what the nodes load.
    """
    out = prepare(out_dir)
    fleet = Fleet(scenario, config, global_config, local_config)
    writer = TrajectoryWriter(out / "trajectories.csv", [r.id for r in scenario.robots])
    try:
        result = fleet.run(writer, on_cycle)
    finally:
        writer.close()
    write_summary(out / "summary.json", build_summary(result))
    write_events(out / "events.json", result)
    if plots:
        t0 = time.perf_counter()
        from .plots import write_all  # matplotlib only when figures are wanted
        write_all(result, out)
        LOG.info("plots written in %.1f s", time.perf_counter() - t0)
    return result


def ids_of(scenario: Scenario) -> Sequence[str]:
    """The robot ids of a scenario, in file order."""
    return [r.id for r in scenario.robots]
