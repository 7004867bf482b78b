"""Replanning (paper Algorithm 3): search around other robots' regions, then choose by travel time.

``avoid_cost`` turns the regions a blocked robot should avoid (the points other
robots will occupy in the coming horizon) into node costs for AGS: cells within
``region_radius_m`` of a point cost ``region_cost`` (the paper's heuristic value
10000) in ``penalty`` mode, or are closed (cost 0, the paper's CloseList variant)
in ``closed`` mode. The map itself is never modified, so "restoring the map" is
implicit. ``GlobalPlanner.replan`` runs the search and the fit with these costs.

``closed_discs`` closes discs around robots that will not move (``blockers``):
always closed, whatever the mode, and checked by the fit as well as the search.
A disc shrinks to leave the replanning robot room to leave where it stands, and
a robot parked on the goal is not closed (no path can go round it).

``choose_path`` is the travel-time comparison ("path meritocracy"):
v̄ = S_passed / T_elapsed, T_new = S_new / v̄, T_old = T_opti + (S_remain − S_pred) / v̄,
and the new path is taken iff T_new < T_old.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Optional, Tuple

import cv2
import numpy as np

from ..gridmap import GridMap
from .ags import disc_kernel
from .config import ReplanConfig


def avoid_cost(grid_map: GridMap, base_cost: np.ndarray, avoid_xy: Optional[np.ndarray],
               cfg: ReplanConfig, keep: Iterable[Tuple[int, int]] = ()) -> np.ndarray:
    """Node costs with the regions around ``avoid_xy`` penalised or closed.

    Args:
        grid_map: gives the cells of the points.
        base_cost: int32 (height, width) costs of the free space (0 = blocked).
        avoid_xy: float (k, 2) region points [m] (None or empty: nothing to avoid).
        cfg: mode, region cost and radius.
        keep: cells that keep their base cost (the robot's own cell and its goal).

    Returns:
        A new int32 array; ``base_cost`` is left unchanged.
    """
    cost = base_cost.copy()
    pts = np.empty((0, 2)) if avoid_xy is None else np.asarray(avoid_xy, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return cost
    if not np.isfinite(pts).all():
        raise ValueError("avoid_xy must be finite")
    row, col = grid_map.world_to_cell(pts[:, 0], pts[:, 1])
    inside = grid_map.in_bounds(row, col)
    mask = np.zeros(cost.shape, dtype=np.uint8)
    mask[row[inside], col[inside]] = 1
    mask = cv2.dilate(mask, disc_kernel(cfg.region_radius_m / grid_map.resolution)).astype(bool)
    for cell in keep:
        mask[cell] = False
    mask &= cost > 0
    cost[mask] = 0 if cfg.mode == "closed" else np.maximum(cost[mask], int(round(cfg.region_cost)))
    return cost


def closed_discs(grid_map: GridMap, centres: np.ndarray, radius_m: float, start_xy: Tuple[float, float],
                 goal_xy: Tuple[float, float]) -> np.ndarray:
    """bool (height, width) mask of the cells whose centres lie within the discs around ``centres``.

    Args:
        grid_map: the grid of the mask.
        centres: float (k, 2) disc centres [m] (off-map ones mark nothing).
        radius_m: the discs' radius [m].
        start_xy: the replanning robot's position [m]. A robot standing inside a disc
            (closer than ``radius_m``, as a robot queued behind a dead one does) gets
            a way out: the disc's cells near it (within the depth it stands inside,
            plus 3 cells) that are no nearer the centre than it (less 1.5 cells) stay
            open, so it can back away, but not slip round the centre closer than it is.
        goal_xy: a disc that holds the goal [m] is left out (no path can go round it).
    """
    mask = np.zeros((grid_map.height, grid_map.width), dtype=bool)
    res = grid_map.resolution
    sx, sy = float(start_xy[0]), float(start_xy[1])
    for cx, cy in np.asarray(centres, dtype=float).reshape(-1, 2):
        if np.hypot(goal_xy[0] - cx, goal_xy[1] - cy) <= radius_m:
            continue
        d_start = float(np.hypot(sx - cx, sy - cy))
        if d_start <= 1.5 * res:
            continue  # the robot stands on it: nothing sensible to close
        row, col = (int(v) for v in grid_map.world_to_cell(cx, cy))
        reach = int(np.ceil(radius_m / res)) + 1
        r0, r1 = max(row - reach, 0), min(row + reach + 1, grid_map.height)
        c0, c1 = max(col - reach, 0), min(col + reach + 1, grid_map.width)
        if r0 >= r1 or c0 >= c1:
            continue  # the disc lies off the map
        rows, cols = np.mgrid[r0:r1, c0:c1]
        x, y = grid_map.cell_to_world(rows, cols)
        dist = np.hypot(x - cx, y - cy)
        disc = dist <= radius_m
        if d_start < radius_m + 1.5 * res:
            exit_ = (dist >= d_start - 1.5 * res) & (np.hypot(x - sx, y - sy) <= radius_m - d_start + 3 * res)
            disc &= ~exit_
        mask[r0:r1, c0:c1] |= disc
    return mask


def optimised_time(pred_m: float, pace_mps: float, cap_s: float, max_pace_mps: Optional[float] = None) -> float:
    """Algorithm 3's T_opti [s]: S_pred at the robot's pace along its path, at most ``cap_s``.

    ``max_pace_mps`` (a stall's bound, see ``ReplanTrigger.max_pace_mps``) caps the pace
    whatever the local plans show; a robot that makes no progress gets ``cap_s``.
    """
    if max_pace_mps is not None and max_pace_mps > 0:
        pace_mps = min(pace_mps, max_pace_mps)
    return min(pred_m / max(pace_mps, 1e-3), cap_s)


@dataclass(frozen=True)
class TravelTimeChoice:
    """Outcome of the travel-time comparison.

    Attributes:
        use_new: True if the new path is faster (T_new < T_old).
        t_new_s: estimated time along the new path [s].
        t_old_s: estimated time along the old path [s].
        mean_speed_mps: v̄ used for both estimates [m/s].
    """

    use_new: bool
    t_new_s: float
    t_old_s: float
    mean_speed_mps: float


def choose_path(passed_m: float, elapsed_s: float, new_length_m: float, t_opti_s: float,
                remain_m: float, pred_m: float, v_ref_mps: Optional[float] = None) -> TravelTimeChoice:
    """Compare the new path against the old one by estimated travel time (Algorithm 3).

    Args:
        passed_m: length the robot has travelled so far (S_passed) [m].
        elapsed_s: time it took (T_costed) [s].
        new_length_m: length of the new path from the robot's position (S_new) [m].
        t_opti_s: duration of the local planner's current optimised trajectory,
            waiting included (T_opti) [s].
        remain_m: remaining length of the old path (S_remain) [m].
        pred_m: length of the old path the optimised trajectory covers (S_pred) [m].
        v_ref_mps: speed used when v̄ is not yet defined (nothing passed yet) [m/s].

    Raises:
        ValueError: a non-finite or negative input, or no usable speed.
    """
    values = (passed_m, elapsed_s, new_length_m, t_opti_s, remain_m, pred_m)
    if not all(math.isfinite(v) and v >= 0 for v in values):
        raise ValueError(f"travel-time inputs must be finite and >= 0, got {values}")
    v_bar = passed_m / elapsed_s if elapsed_s > 0 and passed_m > 0 else (v_ref_mps or 0.0)
    if not (math.isfinite(v_bar) and v_bar > 0):
        raise ValueError("no mean speed: nothing travelled yet and no v_ref_mps given")
    t_new = new_length_m / v_bar
    t_old = t_opti_s + max(remain_m - pred_m, 0.0) / v_bar
    return TravelTimeChoice(use_new=t_new < t_old, t_new_s=t_new, t_old_s=t_old, mean_speed_mps=v_bar)
