"""The loopback socketcand broker: channels, malformed input, and two processes."""
from __future__ import annotations

import os
import subprocess
import sys
import time

import can
import pytest

from canhelpers import collect, collect_until, no_leaks  # noqa: F401 (autouse fixture)
from ommp_ros1.can.broker import HOST, BrokerThread
from ommp_ros1.can.bus import open_bus
from test_bus import free_port


def frame(ident, data, extended=False):
    return can.Message(arbitration_id=ident, data=data, is_extended_id=extended)


@pytest.fixture
def broker():
    with BrokerThread() as running:
        yield running


def test_frames_reach_the_other_clients_of_the_channel_only(broker):
    a, b, other = (open_bus(broker.bus_params(ch)) for ch in ("r0", "r0", "r1"))
    try:
        time.sleep(0.1)  # past the rawmode settle time
        a.send(frame(0x111, bytes([0, 0xC8, 1, 2, 3, 4, 5, 0xFF])))
        b.send(frame(0x1ABCDEF, b"\x01", extended=True))
        got_b, got_a = collect(b, 0.2), collect(a, 0.2)
        assert [(m.arbitration_id, bytes(m.data)) for m in got_b] == [(0x111, bytes([0, 0xC8, 1, 2, 3, 4, 5, 0xFF]))]
        assert got_a[0].arbitration_id == 0x1ABCDEF and got_a[0].is_extended_id
        assert collect(other, 0.1) == []  # another robot's bus
        assert broker.broker.clients("r0") == 2
    finally:
        for bus in (a, b, other):
            bus.shutdown()


def test_malformed_sends_are_dropped_and_counted(broker):
    import socket
    receiver = open_bus(broker.bus_params("r0"))
    try:
        time.sleep(0.1)  # past the rawmode settle time
        with socket.create_connection((HOST, broker.port)) as raw:
            raw.recv(16)
            raw.sendall(b"< open r0 >")
            raw.recv(16)
            raw.sendall(b"< send 111 2 1 >< send zz 1 1 >< send 800 0 >< bogus >< send 123 1 7 >")
            got = collect(receiver, 0.3)
        assert [(m.arbitration_id, bytes(m.data)) for m in got] == [(0x123, b"\x07")]
        assert broker.broker.stats["malformed"] == 4
    finally:
        receiver.shutdown()


SENDER = """
import sys, time, can
from ommp_ros1.can.bus import open_bus
bus = open_bus({"interface": "socketcand", "channel": "r7", "host": "127.0.0.1", "port": int(sys.argv[1])})
time.sleep(0.3)
for i in range(200):
    bus.send(can.Message(arbitration_id=0x221, data=i.to_bytes(2, "big"), is_extended_id=False))
    time.sleep(0.001)
bus.shutdown()
"""


def test_two_processes_talk_through_a_broker_process():
    port = free_port()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    server = subprocess.Popen([sys.executable, "-m", "ommp_ros1.can.broker", "--port", str(port)], env=env,
                              stderr=subprocess.DEVNULL)
    receiver = None
    try:
        receiver = open_bus({"interface": "socketcand", "channel": "r7", "host": HOST, "port": port},
                            timeout_s=10.0)
        sender = subprocess.Popen([sys.executable, "-c", SENDER, str(port)], env=env)
        got = collect_until(receiver, 200, timeout=30.0)
        assert sender.wait(30) == 0
        assert [int.from_bytes(m.data, "big") for m in got] == list(range(200))  # none lost, in order
    finally:
        if receiver is not None:
            receiver.shutdown()
        server.terminate()
        server.wait(5)


def test_a_client_that_stops_reading_loses_frames_and_stalls_no_one(broker, monkeypatch):
    import socket
    from ommp_ros1.can import broker as broker_module
    monkeypatch.setattr(broker_module, "MAX_BUFFERED_BYTES", 16 * 1024)
    stuck = socket.socket()
    stuck.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    stuck.connect((HOST, broker.port))
    stuck.recv(16)
    stuck.sendall(b"< open r0 >")
    stuck.recv(16)
    stuck.sendall(b"< rawmode >")
    stuck.recv(16)  # and never reads again
    sender, receiver = open_bus(broker.bus_params("r0")), open_bus(broker.bus_params("r0"))
    try:
        time.sleep(0.1)
        got = []
        for i in range(6000):  # ~270 kB of frames, far beyond the stuck client's queue
            sender.send(frame(0x111, i.to_bytes(2, "big")))
            while True:
                msg = receiver.recv(0)
                if msg is None:
                    break
                got.append(msg)
        got += collect_until(receiver, 6000 - len(got), timeout=10.0)
        assert [int.from_bytes(m.data, "big") for m in got] == list(range(6000))  # the reader lost none
        assert broker.broker.stats["dropped"] > 0  # the stuck one lost frames instead of growing
    finally:
        sender.shutdown()
        receiver.shutdown()
        stuck.close()
