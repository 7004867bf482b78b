"""What the base driver reports for diagnostics: a status snapshot and frame-rate meters."""
from __future__ import annotations

import collections
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

RATE_WINDOW_S = 1.0  # rates are counted over windows of this length [s]


@dataclass(frozen=True)
class DriverStatus:
    """A snapshot for diagnostics.

    ``control_mode``/``vehicle_state``/``battery_voltage`` are None until the
    first 0x211; ``rates_hz`` maps frame ids to rates over the last second
    (0x111 is what was sent); ``counts`` holds the cumulative counters
    (rx, tx, unknown, short, error_frames, bus_errors, rejected_commands,
    enable_requests, feedback_faults, odometer_resets).
    """

    state: str
    control_mode: Optional[int]
    vehicle_state: Optional[int]
    battery_voltage: Optional[float]
    error_code: int
    error_words: Tuple[str, ...]
    cmd_timed_out: bool
    feedback_age_s: Optional[float]
    rates_hz: Dict[int, float]
    counts: Dict[str, int]
    motors: Dict[int, Dict[str, float]]


class RateMeter:
    """Events per key [1/s] over the last completed window. Written by one thread
    (its owner rolls it); readers take :attr:`rates`, which is replaced whole."""

    def __init__(self, now: float) -> None:
        self._start = now
        self._counts: collections.Counter = collections.Counter()
        self.rates: Dict[int, float] = {}

    def add(self, key: int, now: float) -> None:
        self._counts[key] += 1
        self.roll(now)

    def roll(self, now: float) -> None:
        span = now - self._start
        if span >= RATE_WINDOW_S:
            self.rates = {k: n / span for k, n in sorted(self._counts.items())}
            self._counts.clear()
            self._start = now
