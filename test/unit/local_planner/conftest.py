"""Shared fixtures for the local planner tests."""
from __future__ import annotations

import logging

import pytest

from ommp_ros1.local_planner.config import LocalPlannerConfig


@pytest.fixture(autouse=True)
def _quiet_fallback_warnings():
    """Fallback warnings are expected in some tests; keep the output readable."""
    logging.getLogger("ommp_ros1.local_planner").setLevel(logging.ERROR)
    yield


@pytest.fixture(scope="session")
def config() -> LocalPlannerConfig:
    """The defaults (no jit, so a fresh machine runs the tests without compiling C)."""
    return LocalPlannerConfig()
