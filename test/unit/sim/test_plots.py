"""The run's animation: one frame per chosen sample, each showing the discs where they were."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from PIL import Image

from maphelpers import write_robots
from ommp_ros1.plotting import robot_colours
from ommp_ros1.scenario import load_scenario
from ommp_ros1.sim import plots


def _result(room, tmp_path, samples: int):
    robots = write_robots(tmp_path, [("a", (0.6, 1.4, 0.0), (3.4, 1.4, 0.0))])
    scenario = load_scenario(room, robots)
    times = np.arange(samples) * 0.05
    xy = np.stack([np.linspace(0.6, 3.4, samples), np.full(samples, 1.4)], axis=1)
    states = np.concatenate([xy, np.zeros((samples, 2))], axis=1)[:, None, :]
    return SimpleNamespace(scenario=scenario, robots=[SimpleNamespace(spec=scenario.robots[0])],
                           samples=states, sample_times=times)


def _disc_column(frame: Image.Image) -> float:
    """Mean image column of the pixels in the robot's colour (drawn at alpha 0.85 on white)."""
    rgb = np.asarray(frame.convert("RGB"), dtype=float)
    colour = 255 * (0.85 * np.array(robot_colours(1)[0][:3]) + 0.15)
    columns = np.nonzero(np.linalg.norm(rgb - colour, axis=2) < 40)[1]
    assert columns.size > 20, "the disc is not in the frame"
    return float(columns.mean())


def test_the_gif_has_a_frame_per_chosen_sample_and_the_disc_moves(room, tmp_path):
    result = _result(room, tmp_path, samples=300)
    out = plots.animation(result, tmp_path / "a.gif")
    frames = plots._frames(300)
    assert len(frames) <= plots.MAX_FRAMES + 1 and frames[0] == 0 and frames[-1] == 299
    with Image.open(out) as gif:
        assert gif.n_frames == len(frames)
        columns = []
        for k in (0, gif.n_frames // 2, gif.n_frames - 1):
            gif.seek(k)
            columns.append(_disc_column(gif))
    # 0.6 -> 2.0 -> 3.4 m: the disc moves right by equal steps, and never stays where it began
    assert columns[0] < columns[1] < columns[2]
    assert abs((columns[1] - columns[0]) - (columns[2] - columns[1])) < 3
