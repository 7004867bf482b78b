"""Real-time scheduling of the driver's threads (Linux; where not permitted a warning, and normal scheduling).

The 0x111 stream must keep 200 Hz on a busy machine: its thread runs SCHED_FIFO
(``DriverConfig.tx_realtime_priority``), the rx thread one below, and in the ROS
node every other thread but the main one SCHED_RR below those.
"""
from __future__ import annotations

import logging
import os
import sys
import threading

_LOG = logging.getLogger(__name__)


def checked_priority(value, name: str) -> int:
    """``value`` if it is a real-time priority (an integer 0-99, 0 = normal scheduling).

    Raises:
        ValueError: it is not; the message names ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 99:
        raise ValueError(f"{name} must be an integer 0-99 (0 = off), got {value!r}")
    return value


def make_realtime(priority: int) -> None:
    """Give the calling thread SCHED_FIFO ``priority``."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))  # 0 = this thread on Linux
    except (AttributeError, OSError) as err:
        _LOG.warning("cannot give the %s thread real-time priority %d (%s); running without",
                     threading.current_thread().name, priority, err)


def realtime_other_threads(priority: int) -> None:
    """Every thread of this process but the main one still on the normal scheduler gets SCHED_RR ``priority``.

    The 0x111 thread needs the GIL for each frame, and a rospy thread that holds it
    while preempted by the rest of a busy machine held the tick back: 4-robot fleets
    on 2 cores lost 0x111 frames down to 178 Hz in 1-s windows with only the tx and
    rx threads real-time. Threads started later inherit the priority from the thread
    that starts them. A short switch interval makes a holder hand the GIL over within
    0.5 ms, not 5. The main thread stays normal: real-time, the node no longer ended on
    SIGINT (roslaunch escalated to SIGKILL, so the zero-speed frames and standby of a
    clean shutdown were never sent). Round-robin, so that threads of one priority
    share a core. Warns once where not permitted.
    """
    sys.setswitchinterval(0.0005)
    for tid in os.listdir("/proc/self/task"):
        if int(tid) == os.getpid():
            continue  # the main thread
        try:
            if os.sched_getscheduler(int(tid)) == os.SCHED_OTHER:
                os.sched_setscheduler(int(tid), os.SCHED_RR, os.sched_param(priority))
        except ProcessLookupError:
            continue  # the thread ended meanwhile
        except (AttributeError, OSError) as err:
            _LOG.warning("cannot give this process's threads real-time priority %d (%s); running without",
                         priority, err)
            return
