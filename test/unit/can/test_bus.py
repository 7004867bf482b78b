"""open_bus: parameters, bounded retry, and the error that names the channel."""
from __future__ import annotations

import socket
import threading
import time

import can
import pytest

from canhelpers import no_leaks  # noqa: F401 (autouse fixture)
from ommp_ros1.can.broker import BrokerThread
from ommp_ros1.can.bus import describe, open_bus
from ommp_ros1.errors import DriverInitError


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_opens_any_interface_from_a_dict():
    bus = open_bus({"interface": "virtual", "channel": "bus-test", "bitrate": 500000})
    try:
        assert isinstance(bus, can.BusABC) and bus.channel_info
    finally:
        bus.shutdown()


def test_missing_interface_is_an_init_error():
    with pytest.raises(DriverInitError, match="lack 'interface'"):
        open_bus({"channel": "can0"})


def test_unknown_interface_fails_at_once():
    start = time.monotonic()
    with pytest.raises(DriverInitError, match="no_such_if can0"):
        open_bus({"interface": "no_such_if", "channel": "can0"}, timeout_s=5.0)
    assert time.monotonic() - start < 1.0


def test_absent_server_gives_up_after_the_timeout_naming_the_channel():
    port = free_port()
    with pytest.raises(DriverInitError, match=rf"socketcand robot_3@127.0.0.1:{port}: did not appear within 0.3 s"):
        open_bus({"interface": "socketcand", "channel": "robot_3", "host": "127.0.0.1", "port": port},
                 timeout_s=0.3, retry_period_s=0.05)


def test_retries_until_a_late_server_appears():
    port = free_port()
    started = []
    timer = threading.Timer(0.3, lambda: started.append(BrokerThread(port)))
    timer.start()
    try:
        bus = open_bus({"interface": "socketcand", "channel": "late", "host": "127.0.0.1", "port": port},
                       timeout_s=5.0, retry_period_s=0.05)
        bus.shutdown()
    finally:
        timer.join()
        for broker in started:
            broker.close()


def test_refused_channel_is_an_init_error():
    with BrokerThread(0, channels=["robot_0"]) as broker:
        with pytest.raises(DriverInitError, match="robot_9"):
            open_bus(broker.bus_params("robot_9"), timeout_s=0.2, retry_period_s=0.05)


def test_describe_names_host_and_port():
    assert describe({"interface": "socketcan", "channel": "can0"}) == "socketcan can0"
