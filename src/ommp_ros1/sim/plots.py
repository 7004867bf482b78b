"""Figures of a run: paths on the map, speeds, separation, solve times, and a GIF.

File names in the output folder: ``trajectories.png`` (the paper's Fig. "OM-MP
planning": every robot's driven path on the map, coloured by robot),
``speeds.png`` (its Fig. "completeness": each robot's speed over time),
``separation.png`` (the smallest pairwise centre distance over time against
2 x radius), ``solve_times.png`` (histogram of the local solves) and
``animation.gif`` (Pillow, at most ``MAX_FRAMES`` frames so it stays small).
Drawing reuses ``ommp_ros1.plotting``.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import List

import numpy as np

from ..plotting import draw_robots, map_axes, plt, robot_colours, save

MAX_FRAMES = 120  # frames of the animation (its size grows with them)
GIF_FPS = 10
GIF_DPI = 60


def write_all(result, out_dir: str | Path) -> List[Path]:
    """Write every figure of ``result`` (a ``fleet.SimResult``) to ``out_dir``; returns the files."""
    out = Path(out_dir)
    files = [trajectories(result, out / "trajectories.png"), speeds(result, out / "speeds.png"),
             separation(result, out / "separation.png"), solve_times(result, out / "solve_times.png")]
    if len(result.sample_times) > 1:
        files.append(animation(result, out / "animation.gif"))
    return files


def _title(result, what: str) -> str:
    return f"{result.scenario.name}, {len(result.robots)} robots: {what}"


def trajectories(result, out: Path) -> Path:
    """Driven paths on the map, starts as discs, goals as crosses, final poses as rings."""
    fig, ax = map_axes(result.scenario.map, _title(result, "driven paths"))
    draw_robots(ax, result.scenario, labels=len(result.robots) <= 32)
    colours = robot_colours(len(result.robots))
    states = result.samples
    r = result.scenario.robot_radius
    for i, colour in enumerate(colours):
        if len(states):
            ax.plot(states[:, i, 0], states[:, i, 1], color=colour, lw=1.2)
            ax.add_patch(plt.Circle(states[-1, i, :2], r, fill=False, color=colour, lw=1.5, ls="--"))
    return save(fig, out)


def speeds(result, out: Path) -> Path:
    """Each robot's speed (mean of its wheel speeds) over time."""
    fig, ax = plt.subplots(figsize=(9, 4.5))
    colours = robot_colours(len(result.robots))
    for i, (robot, colour) in enumerate(zip(result.robots, colours)):
        if len(result.samples):
            v = 0.5 * (result.samples[:, i, 2] + result.samples[:, i, 3])
            ax.plot(result.sample_times, v, color=colour, lw=1, label=robot.id)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title(_title(result, "speed of each robot"))
    if len(result.robots) <= 16:
        ax.legend(fontsize=7, ncol=2, loc="upper right")
    ax.grid(alpha=0.3)
    return save(fig, out)


def separation(result, out: Path) -> Path:
    """Smallest distance between any two robot centres per sample window, against 2 x radius."""
    fig, ax = plt.subplots(figsize=(9, 4))
    sep = np.asarray(result.separation, dtype=float)
    t = result.sample_times[1:1 + len(sep)]
    ax.plot(t, sep[:len(t)], lw=1, label="smallest pairwise distance")
    ax.axhline(2 * result.scenario.robot_radius, color="r", ls="--", label="2 x radius")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    finite = sep[np.isfinite(sep)]
    if finite.size:
        ax.set_ylim(0, max(3.0, float(np.percentile(finite, 90))))
    ax.set_title(_title(result, f"min separation {result.safety.min_separation_m:.3f} m"))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, out)


def solve_times(result, out: Path) -> Path:
    """Histogram of every local solve's time, with the solve limit marked."""
    fig, ax = plt.subplots(figsize=(7, 4))
    ms = np.array([s for r in result.robots for s in r.solve_s]) * 1e3
    if ms.size:
        ax.hist(ms, bins=50, log=True)
        ax.axvline(float(np.median(ms)), color="k", ls=":", label=f"median {np.median(ms):.1f} ms")
    ax.axvline(50.0, color="r", ls="--", label="solve period 50 ms")
    ax.set_xlabel("solve time [ms]")
    ax.set_ylabel("solves")
    ax.set_title(_title(result, f"{ms.size} local solves"))
    ax.legend(fontsize=8)
    return save(fig, out)


def animation(result, out: Path) -> Path:
    """A GIF of the robots' discs moving over the map.

    The map, axes and goals are drawn once and each frame only restores that
    background and draws the discs and the title on it: redrawing the whole
    figure per frame (matplotlib's ``FuncAnimation.save``) laid out every tick
    label again and took 17 of a 16-robot run's 57 s.
    """
    from PIL import Image

    fig, ax = map_axes(result.scenario.map, _title(result, "t = 0.0 s"), width_in=6.0)
    fig.set_dpi(GIF_DPI)
    colours = robot_colours(len(result.robots))
    r = result.scenario.robot_radius
    for robot, colour in zip(result.robots, colours):
        ax.plot(robot.spec.goal.x, robot.spec.goal.y, marker="x", color=colour, ms=5)
    discs = [ax.add_patch(plt.Circle(result.samples[0, i, :2], r, color=c, alpha=0.85, animated=True))
             for i, c in enumerate(colours)]
    title = ax.title
    title.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for k in _frames(len(result.sample_times)):
        canvas.restore_region(background)
        for i, disc in enumerate(discs):
            disc.center = (float(result.samples[k, i, 0]), float(result.samples[k, i, 1]))
            ax.draw_artist(disc)
        title.set_text(_title(result, f"t = {result.sample_times[k]:.1f} s"))
        ax.draw_artist(title)
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB"))
    plt.close(fig)
    out.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(out, save_all=True, append_images=images[1:], duration=int(1000 / GIF_FPS), loop=0)
    return out


def _frames(samples: int) -> List[int]:
    """At most about ``MAX_FRAMES`` sample indices, evenly spaced, the last sample always included."""
    step = max(1, int(math.ceil(samples / MAX_FRAMES)))
    frames = list(range(0, samples, step))
    if frames[-1] != samples - 1:
        frames.append(samples - 1)
    return frames
