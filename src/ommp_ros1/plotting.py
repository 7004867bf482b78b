"""Drawing maps, robots and paths to PNG files with matplotlib (headless Agg backend)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from .gridmap import GridMap  # noqa: E402
from .scenario import Scenario  # noqa: E402


def robot_colours(count: int):
    """One distinct colour per robot (cycled through tab20)."""
    cmap = plt.get_cmap("tab20")
    return [cmap(i % 20) for i in range(count)]


def map_axes(grid: GridMap, title: str = "", width_in: float = 10.0):
    """A figure and axes showing ``grid`` in map-frame metres (obstacles black, unknown grey)."""
    w, h = grid.size_m
    fig, ax = plt.subplots(figsize=(width_in, max(3.0, width_in * h / w)))
    shade = np.where(grid.data == 0, 1.0, np.where(grid.data < 0, 0.6, 0.0))
    ox, oy, yaw = grid.origin
    if abs(yaw) > 1e-9:
        raise ValueError(f"{grid.source}: drawing maps with a rotated origin is not supported")
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", interpolation="nearest",
              extent=(ox, ox + w, oy, oy + h))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.set_aspect("equal")
    return fig, ax


def draw_robots(ax, scenario: Scenario, labels: bool = True) -> None:
    """Starts as filled discs of the robot radius with a heading tick, goals as crosses."""
    colours = robot_colours(len(scenario.robots))
    r = scenario.robot_radius
    for colour, robot in zip(colours, scenario.robots):
        sx, sy, syaw = robot.start
        ax.add_patch(plt.Circle((sx, sy), r, color=colour, alpha=0.8))
        ax.plot([sx, sx + r * math.cos(syaw)], [sy, sy + r * math.sin(syaw)], color="k", lw=1)
        ax.plot(robot.goal.x, robot.goal.y, marker="x", color=colour, ms=8, mew=2)
        ax.add_patch(plt.Circle(robot.goal[:2], r, fill=False, color=colour, lw=1))
        if labels:
            ax.annotate(robot.id, (sx, sy), fontsize=6, ha="center", va="center")


def draw_paths(ax, paths: Sequence[np.ndarray], colours, **style) -> None:
    """Polylines (each an (n, 2) array [m]) in the given colours."""
    for colour, xy in zip(colours, paths):
        if xy is not None and len(xy):
            ax.plot(xy[:, 0], xy[:, 1], color=colour, **style)


def save(fig, out: str | Path, dpi: int = 120) -> Path:
    """Write the figure to ``out`` (folders created) and close it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def scenario_figure(scenario: Scenario, out: str | Path, title: Optional[str] = None) -> Path:
    """Draw the scenario's map with every robot's start and goal to ``out``."""
    fig, ax = map_axes(scenario.map, title or f"{scenario.name}: {len(scenario.robots)} robots")
    draw_robots(ax, scenario)
    return save(fig, out)
