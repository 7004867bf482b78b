"""Shared fixtures: small maps written to temporary folders."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from maphelpers import write_map


@pytest.fixture
def room(tmp_path: Path) -> Path:
    """A 4 m x 2 m room (40 x 20 px at 0.1 m) with a 1-px wall and a pillar at x 2.0-2.3, y 0.5-0.8."""
    px = np.full((20, 40), 254, np.uint8)
    px[0, :] = px[-1, :] = 0
    px[:, 0] = px[:, -1] = 0
    px[20 - 8:20 - 5, 20:23] = 0  # rows counted from the top of the image
    return write_map(tmp_path, px)
