"""What a run writes: ``trajectories.csv`` (streamed while it runs) and ``summary.json``.

The CSV has one row per robot per sample instant, every robot at the same
instants: ``t,robot,x,y,theta,v_left,v_right`` (s, -, m, m, rad, m/s, m/s).
Rows are flushed as they are written, so a run that stops early (deadlock,
error, Ctrl-C) leaves everything up to its last sample. ``summary.json`` has
the issue's keys plus ``stop_reason``, which says why the run ended.
``events.json`` lists what the summary only counts: every collision and
obstacle contact (time, robots, place, depth), every replan answer, and the
yielding rule's decisions.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Dict, Optional, Sequence

import numpy as np

from ..errors import OmmpError

HEADER = ("t", "robot", "x", "y", "theta", "v_left", "v_right")
SUMMARY_KEYS = ("scenario", "map", "robot_radius", "robots", "makespan_s", "sum_of_arrival_s",
                "min_separation_m", "collisions", "deadlock", "solve_ms", "fallbacks", "wall_s",
                "stop_reason")
ROBOT_KEYS = ("id", "start", "goal", "reached", "arrival_s", "path_length_m", "replans")


class OutputError(OmmpError):
    """The output folder or one of its files cannot be written."""


def prepare(out_dir: str | Path) -> Path:
    """Create ``out_dir`` (and parents); raise OutputError naming it if that fails."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{out}: cannot create the output folder ({err.strerror})") from err
    if not out.is_dir():
        raise OutputError(f"{out}: is not a folder")
    return out


class TrajectoryWriter:
    """Streams samples to ``trajectories.csv`` and keeps them for the plots.

    Args:
        path: the CSV file.
        ids: robot ids, in column order of the states given to ``write``.
    """

    def __init__(self, path: str | Path, ids: Sequence[str]) -> None:
        self.path = Path(path)
        self.ids = list(ids)
        try:
            self._stream = open(self.path, "w", newline="", encoding="utf-8")
        except OSError as err:
            raise OutputError(f"{self.path}: cannot write ({err.strerror})") from err
        self._csv = csv.writer(self._stream)
        self._csv.writerow(HEADER)
        self.times: list = []
        self.states: list = []  # per sample: (n, 5) [x, y, v_r, v_l, theta]

    def write(self, t: float, states: np.ndarray) -> None:
        """One sample: ``states`` (n, 5) rows [x, y, v_r, v_l, theta] at time ``t`` [s]."""
        for rid, (x, y, vr, vl, th) in zip(self.ids, states):
            theta = math.atan2(math.sin(th), math.cos(th))
            self._csv.writerow((f"{t:.3f}", rid, f"{x:.4f}", f"{y:.4f}", f"{theta:.4f}",
                                f"{vl:.4f}", f"{vr:.4f}"))
        self._stream.flush()
        self.times.append(t)
        self.states.append(np.array(states, dtype=float))

    def close(self) -> None:
        """Close the file (idempotent)."""
        if not self._stream.closed:
            self._stream.close()

    def arrays(self):
        """(times (m,), states (m, n, 5)) of everything written."""
        if not self.times:
            return np.zeros(0), np.zeros((0, len(self.ids), 5))
        return np.array(self.times), np.stack(self.states)


def write_summary(path: str | Path, summary: Dict[str, Any]) -> Path:
    """Write ``summary`` (the keys of SUMMARY_KEYS, in that order) as JSON."""
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    extra = [k for k in summary if k not in SUMMARY_KEYS]
    if missing or extra:
        raise ValueError(f"summary keys: missing {missing}, unexpected {extra}")
    doc = {k: _clean(summary[k]) for k in SUMMARY_KEYS}
    path = Path(path)
    try:
        with open(path, "w", encoding="utf-8") as stream:
            json.dump(doc, stream, indent=2)
            stream.write("\n")
    except OSError as err:
        raise OutputError(f"{path}: cannot write ({err.strerror})") from err
    return path


def write_events(path: str | Path, result) -> Path:
    """Write the collisions, obstacle contacts, replan answers, yielding and make-way decisions of a run."""
    from dataclasses import asdict
    doc = {"collisions": [asdict(c) for c in result.safety.collisions],
           "obstacle_contacts": [asdict(c) for c in result.safety.obstacle_contacts],
           "replans": [asdict(e) for e in result.events],
           "yielding": [list(e) for e in getattr(result, "yielding_events", None) or ()],
           "make_way": [list(e) for e in getattr(result, "make_way_events", None) or ()]}
    path = Path(path)
    try:
        path.write_text(json.dumps(_clean(doc), indent=1) + "\n", encoding="utf-8")
    except OSError as err:
        raise OutputError(f"{path}: cannot write ({err.strerror})") from err
    return path


def _clean(value: Any) -> Any:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return round(v, 6) if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def round_or_none(value: Optional[float], digits: int = 3) -> Optional[float]:
    """``value`` rounded, or None if it is None or not finite."""
    if value is None or not math.isfinite(value):
        return None
    return round(float(value), digits)
