"""The local NLP's symbolic parameter vector and its numeric packing, in one place (see nlp.py)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .model import NX

if TYPE_CHECKING:
    from .nlp import NlpInput


class NlpParams:
    """Symbolic parameter vector and its numeric packing, in one place."""

    def __init__(self, n: int, k: int, s: int) -> None:
        self.n, self.k, self.s = n, k, s
        self.q0 = ca.SX.sym("q0", NX)
        self.goal = ca.SX.sym("goal", 2)
        self.stop = ca.SX.sym("stop")
        self.goal_line = ca.SX.sym("goal_line", 3)
        self.path_scale = ca.SX.sym("path_scale")
        self._ref = ca.SX.sym("ref", 2 * n)
        self._normal = ca.SX.sym("normal", 2 * n)
        self._obs = ca.SX.sym("obs", 2 * k * (n + 1))
        self.d0 = ca.SX.sym("d0", k)
        self.omega = ca.SX.sym("omega", k)
        self.b_prev = ca.SX.sym("b_prev", k)
        self.decay = ca.SX.sym("decay", k)
        self._planes = ca.SX.sym("planes", 3 * s * (n + 1))
        self._stop_xy = ca.SX.sym("stop_xy", 2 * k)
        self.room0 = ca.SX.sym("room0", k)
        self.vector = ca.vertcat(self.q0, self.goal, self.stop, self.goal_line, self.path_scale, self._ref,
                                 self._normal, self._obs, self.d0, self.omega, self.b_prev, self.decay,
                                 self._planes, self._stop_xy, self.room0)

    def ref(self, k: int) -> ca.SX:
        return self._ref[2 * (k - 1): 2 * k]

    def normal(self, k: int) -> ca.SX:
        return self._normal[2 * (k - 1): 2 * k]

    def obs(self, j: int, k: int) -> ca.SX:
        i = 2 * (j * (self.n + 1) + k)
        return self._obs[i: i + 2]

    def stop_xy(self, j: int) -> ca.SX:
        return self._stop_xy[2 * j: 2 * j + 2]

    def plane(self, k: int, i: int) -> ca.SX:
        j = 3 * (k * self.s + i)
        return self._planes[j: j + 3]

    def pack(self, d: "NlpInput") -> np.ndarray:
        return np.concatenate([d.q0, d.goal, [d.stop], d.goal_line, [d.path_scale], np.ravel(d.ref),
                               np.ravel(d.normal), np.ravel(d.obs), d.d0, d.omega, d.b_prev, d.decay,
                               np.ravel(d.planes), np.ravel(d.stop_xy), d.room0]).astype(float)
