"""The package's generated messages for the ROS adapter tests (rospy's classes, no master)."""
from __future__ import annotations

import importlib
from pathlib import Path

import pytest

DEVEL = Path(__file__).resolve().parents[3] / ".catkin_ws/devel/lib/python3/dist-packages/ommp_ros1"


def generated_messages():
    """``ommp_ros1.msg`` from the catkin workspace that `make ws` builds."""
    pytest.importorskip("rospy")
    import ommp_ros1
    if not (DEVEL / "msg").is_dir():
        pytest.fail(f"messages not generated: run `make ws` ({DEVEL / 'msg'} missing)")
    if str(DEVEL) not in ommp_ros1.__path__:
        ommp_ros1.__path__.append(str(DEVEL))
    return importlib.import_module("ommp_ros1.msg")


@pytest.fixture(scope="module")
def msgs():
    return generated_messages()
