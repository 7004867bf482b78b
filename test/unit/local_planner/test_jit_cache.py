"""The jit path: compiled once into the cache, then loaded; same answers as without jit."""
from __future__ import annotations

import dataclasses

import numpy as np

from ommp_ros1.local_planner.config import (BarrierConfig, HorizonConfig, LocalPlannerConfig,
                                            SolverConfig)
from ommp_ros1.local_planner.nlp import LocalNlp, empty_input


def _small(tmp_path, jit):
    return LocalPlannerConfig(horizon=HorizonConfig(matching_points=4),
                              barrier=BarrierConfig(max_obstacles=0, slot_buckets=(0,)),
                              solver=SolverConfig(jit=jit, cache_dir=str(tmp_path)))


def _solve(nlp, config):
    data = empty_input(config, 0, 0)
    data.q0 = np.array([0.0, 0.0, 0.5, 0.5, 0.0])
    data.ref = np.column_stack([np.linspace(0.1, 0.4, 4), np.zeros(4)])
    data.normal = np.tile([0.0, 1.0], (4, 1))
    data.goal = np.array([3.0, 0.0])
    x = np.tile(data.q0, (5, 1))
    return nlp.solve(data, x, np.zeros((4, 2)))


def test_compiled_once_then_loaded(tmp_path):
    jit_cfg = _small(tmp_path, True)
    first = LocalNlp(jit_cfg, 0, "fatrop", 0)
    libraries = sorted(tmp_path.glob("*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    again = LocalNlp(jit_cfg, 0, "fatrop", 0)  # a second node start: no compilation
    assert libraries[0].stat().st_mtime_ns == stamp
    plain = LocalNlp(dataclasses.replace(jit_cfg, solver=SolverConfig(jit=False)), 0, "fatrop", 0)
    results = [_solve(n, jit_cfg) for n in (first, again, plain)]
    assert all(r.success for r in results)
    np.testing.assert_allclose(results[0].states, results[2].states, atol=1e-6)
    np.testing.assert_allclose(results[1].states, results[2].states, atol=1e-6)


def test_changed_parameters_compile_a_new_library(tmp_path):
    LocalNlp(_small(tmp_path, True), 0, "fatrop", 0)
    other = dataclasses.replace(_small(tmp_path, True), horizon=HorizonConfig(matching_points=4, step_s=0.05))
    LocalNlp(other, 0, "fatrop", 0)
    assert len(list(tmp_path.glob("*.so"))) == 2
