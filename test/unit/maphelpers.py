"""Helpers for tests: write small map_server maps and robots files."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import yaml


def write_map(folder: Path, pixels: np.ndarray, name: str = "m", **meta) -> Path:
    """Write ``pixels`` (top row first) as NAME.png with a map_server YAML; return the YAML path."""
    cv2.imwrite(str(folder / f"{name}.png"), pixels)
    doc = {"image": f"{name}.png", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196}
    doc.update(meta)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def write_robots(folder: Path, robots, name: str = "r", **extra) -> Path:
    """Write a robots YAML file; ``robots`` is a list of (id, start, goal)."""
    doc = {"robots": [{"id": i, "start": list(s), "goal": list(g)} for i, s, g in robots]}
    doc.update(extra)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


