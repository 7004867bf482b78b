"""Reading and writing maps in the map_server format (YAML + image).

The YAML keys are map_server's: ``image`` (relative to the YAML file),
``resolution`` [m/px], ``origin`` [x, y, yaw], ``negate``, ``occupied_thresh``,
``free_thresh`` and optionally ``mode`` (``trinary``, the default, or ``scale``).
Pixels are classified as map_server does: p = (255 - v) / 255 (v / 255 when
negated); p > occupied_thresh is occupied (100), p < free_thresh is free (0),
anything between is unknown (-1) in trinary mode or a scaled 1..99 in scale
mode. As in map_server, trinary mode averages an alpha channel in with the
colour channels, while scale mode ignores it for the colour and makes a
translucent in-between pixel unknown. The image is read with OpenCV.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Dict

import cv2
import numpy as np
import yaml

from .config import load_yaml
from .errors import ConfigError, MapError
from .gridmap import FREE, OCCUPIED, UNKNOWN, GridMap

_MODES = ("trinary", "scale")


def load_map(yaml_path: str | os.PathLike) -> GridMap:
    """Load a map_server map.

    Raises:
        MapError: the YAML is missing or malformed, a key is missing or out of
            range, or the image is missing or unreadable. Nothing is returned
            half-loaded.
    """
    path = Path(yaml_path)
    meta = _read_meta(path)
    image_path = (path.parent / meta["image"]).resolve()
    pixels = cv2.imread(str(image_path), cv2.IMREAD_UNCHANGED)
    if pixels is None:
        reason = "no such file" if not image_path.exists() else "not an image OpenCV can read"
        raise MapError(f"{path}: image {image_path} cannot be read ({reason})")
    data = classify(pixels, meta["negate"], meta["occupied_thresh"], meta["free_thresh"], meta["mode"])
    origin = tuple(float(v) for v in meta["origin"])
    return GridMap(data=np.flipud(data).copy(), resolution=meta["resolution"],
                   origin=origin, source=str(path))


def classify(pixels: np.ndarray, negate: bool, occupied_thresh: float,
             free_thresh: float, mode: str = "trinary") -> np.ndarray:
    """Turn an image (rows top-down, as read by OpenCV) into OccupancyGrid values.

    Returns an int8 array in the image's own row order (top row first).
    """
    grey, alpha = _grey_and_alpha(pixels, with_alpha=mode == "trinary")
    value = 255.0 - grey if negate else grey
    occ = (255.0 - value) / 255.0
    out = np.full(occ.shape, UNKNOWN, dtype=np.int8)
    out[occ > occupied_thresh] = OCCUPIED
    out[occ < free_thresh] = FREE
    between = (occ <= occupied_thresh) & (occ >= free_thresh)
    if mode == "scale":
        ratio = (occ - free_thresh) / max(occupied_thresh - free_thresh, 1e-9)
        out[between] = (1 + 98 * ratio[between]).astype(np.int8)
        if alpha is not None:
            out[between & (alpha < 255)] = UNKNOWN
    return out


def save_map(grid: GridMap, yaml_path: str | os.PathLike, image_name: str | None = None) -> None:
    """Write ``grid`` as a map_server map: a PNG (0 occupied, 254 free, 205 unknown) and its YAML."""
    path = Path(yaml_path)
    image_name = image_name or path.with_suffix(".png").name
    pixels = np.full(grid.data.shape, 205, dtype=np.uint8)
    pixels[grid.data == FREE] = 254
    pixels[grid.data >= OCCUPIED] = 0
    if not cv2.imwrite(str(path.parent / image_name), np.flipud(pixels)):
        raise MapError(f"{path.parent / image_name}: cannot write the image")
    meta = {
        "image": image_name,
        "resolution": float(grid.resolution),
        "origin": [float(v) for v in grid.origin],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    with open(path, "w", encoding="utf-8") as stream:
        yaml.safe_dump(meta, stream, sort_keys=False)


def _read_meta(path: Path) -> Dict[str, Any]:
    try:
        meta = load_yaml(path)
    except ConfigError as err:
        raise MapError(str(err)) from err
    if not isinstance(meta, dict):
        raise MapError(f"{path}: expected a mapping of map_server keys, got {type(meta).__name__}")
    missing = [k for k in ("image", "resolution", "origin") if k not in meta]
    if missing:
        raise MapError(f"{path}: missing key(s) {', '.join(missing)}")
    out: Dict[str, Any] = {"image": str(meta["image"])}
    out["resolution"] = _number(path, meta, "resolution")
    if not out["resolution"] > 0:
        raise MapError(f"{path}: resolution must be positive, got {meta['resolution']}")
    origin = meta["origin"]
    if not (isinstance(origin, (list, tuple)) and len(origin) == 3
            and all(isinstance(v, (int, float)) and math.isfinite(v) for v in origin)):
        raise MapError(f"{path}: origin must be [x, y, yaw] numbers, got {origin!r}")
    out["origin"] = origin
    out["negate"] = bool(meta.get("negate", 0))
    out["occupied_thresh"] = _number(path, meta, "occupied_thresh", 0.65)
    out["free_thresh"] = _number(path, meta, "free_thresh", 0.196)
    if not 0 <= out["free_thresh"] <= out["occupied_thresh"] <= 1:
        raise MapError(f"{path}: need 0 <= free_thresh <= occupied_thresh <= 1, got "
                       f"{out['free_thresh']} and {out['occupied_thresh']}")
    out["mode"] = str(meta.get("mode", "trinary"))
    if out["mode"] not in _MODES:
        raise MapError(f"{path}: mode {out['mode']!r} is not supported (use one of {', '.join(_MODES)})")
    return out


def _number(path: Path, meta: Dict[str, Any], key: str, default: float | None = None) -> float:
    value = meta.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapError(f"{path}: {key} must be a finite number, got {value!r}")
    return float(value)


def _grey_and_alpha(pixels: np.ndarray, with_alpha: bool):
    if pixels.dtype == np.uint16:
        pixels = (pixels // 257).astype(np.uint8)
    if pixels.ndim == 2:
        return pixels.astype(float), None
    if pixels.shape[2] == 4 and not with_alpha:
        return pixels[:, :, :3].astype(float).mean(axis=2), pixels[:, :, 3]
    return pixels.astype(float).mean(axis=2), None
