"""Fixtures for the CAN driver tests: leak checks, virtual bus pairs, a sniffer."""
from __future__ import annotations

import threading
import time
from typing import Callable, List

import can
import pytest


@pytest.fixture(autouse=True)
def no_leaks():
    """Fail a test that leaves a bus open or a thread running (python-can's conftest idea)."""
    before = set(threading.enumerate())
    opened: List[can.BusABC] = []
    original = can.BusABC.__init__

    def tracking_init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        opened.append(self)

    can.BusABC.__init__ = tracking_init
    try:
        yield
    finally:
        can.BusABC.__init__ = original
    left = [bus.channel_info for bus in opened if not bus._is_shutdown]
    for bus in opened:
        if not bus._is_shutdown:
            bus.shutdown()
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline:
        threads = [t.name for t in set(threading.enumerate()) - before if t.is_alive()]
        if not threads:
            break
        time.sleep(0.02)
    assert not left, f"buses left open: {left}"
    assert not threads, f"threads left running: {threads}"


@pytest.fixture
def virtual_channel(request) -> str:
    """A virtual-bus channel name unique to the test."""
    return f"test-{request.node.name}"


@pytest.fixture
def make_bus(virtual_channel) -> Callable[[], can.BusABC]:
    """Open buses on the test's virtual channel; all are shut down after the test."""
    buses: List[can.BusABC] = []

    def make() -> can.BusABC:
        bus = can.Bus(interface="virtual", channel=virtual_channel, ignore_config=True)
        buses.append(bus)
        return bus

    yield make
    for bus in buses:
        bus.shutdown()


def collect(bus: can.BusABC, seconds: float) -> List[can.Message]:
    """Every frame ``bus`` receives within ``seconds``."""
    frames = []
    end = time.monotonic() + seconds
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return frames
        msg = bus.recv(left)
        if msg is not None:
            frames.append(msg)


def collect_until(bus: can.BusABC, count: int, timeout: float) -> List[can.Message]:
    """Frames ``bus`` receives until ``count`` arrived or ``timeout`` seconds passed
    (generous timeouts keep tests correct on a loaded machine without slowing them)."""
    frames: List[can.Message] = []
    end = time.monotonic() + timeout
    while len(frames) < count and time.monotonic() < end:
        msg = bus.recv(0.1)
        if msg is not None:
            frames.append(msg)
    return frames


def wait_for(predicate: Callable[[], bool], timeout: float = 2.0, what: str = "condition") -> None:
    """Poll ``predicate`` until true; fail the test after ``timeout`` seconds."""
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.01)


def drain(bus: can.BusABC) -> int:
    """Discard the frames ``bus`` has queued; return how many."""
    count = 0
    while bus.recv(0) is not None:
        count += 1
    return count
