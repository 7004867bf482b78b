"""The driver's real-time scheduling (``can/realtime.py``), with the kernel calls recorded, not made."""
from __future__ import annotations

import os
import sys
import threading

import pytest

from ommp_ros1.can import realtime


@pytest.fixture
def other_thread():
    """The id of one of two more threads of this process, alive while the test runs."""
    stop = threading.Event()
    threads = [threading.Thread(target=stop.wait, daemon=True) for _ in range(2)]
    for thread in threads:
        thread.start()
    yield threads[0].native_id
    stop.set()
    for thread in threads:
        thread.join()


@pytest.fixture(autouse=True)
def _switch_interval():
    before = sys.getswitchinterval()
    yield
    sys.setswitchinterval(before)


def test_every_thread_but_the_main_one_gets_round_robin(monkeypatch, other_thread):
    calls = []
    monkeypatch.setattr(os, "sched_getscheduler", lambda tid: os.SCHED_OTHER)
    monkeypatch.setattr(os, "sched_setscheduler", lambda tid, policy, param: calls.append((tid, policy, param)))
    realtime.realtime_other_threads(8)
    tids = {tid for tid, _, _ in calls}
    assert other_thread in tids and os.getpid() not in tids
    assert all(policy == os.SCHED_RR and param.sched_priority == 8 for _, policy, param in calls)
    assert sys.getswitchinterval() == pytest.approx(0.0005)


def test_threads_already_real_time_keep_their_priority(monkeypatch, other_thread):
    calls = []
    monkeypatch.setattr(os, "sched_getscheduler", lambda tid: os.SCHED_FIFO if tid == other_thread else os.SCHED_OTHER)
    monkeypatch.setattr(os, "sched_setscheduler", lambda tid, policy, param: calls.append(tid))
    realtime.realtime_other_threads(8)
    assert other_thread not in calls


def test_not_permitted_warns_once_and_runs_on(monkeypatch, caplog, other_thread):
    def refuse(*_args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_getscheduler", lambda tid: os.SCHED_OTHER)
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    realtime.realtime_other_threads(8)
    assert caplog.text.count("threads real-time priority 8") == 1
