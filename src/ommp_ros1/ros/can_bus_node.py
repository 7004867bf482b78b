"""``can_bus``: the loopback CAN bus (socketcand-protocol broker) for machines without SocketCAN.

Parameters (private):
    ~port (int, 29536): TCP port on 127.0.0.1 (the broker never binds anything else).
    ~channels (list of str, optional): the channel names clients may open, one per
        robot (default: any name).
    ~realtime_priority (int, 7; 0 = off): SCHED_RR priority of the broker's threads, below
        every thread of the drivers (0x111 10, rx 9, rospy 8: a driver thread holding the GIL
        must not wait for the broker). The broker stands in for the kernel's CAN stack,
        which the software under test never starves: it stamps the frames the drivers'
        odometry integrates, and every 0x111 frame passes its sockets. (In a fleet_e2e
        run whose 0x111 fell to 176-197 Hz it was the one process on that path still on
        the normal scheduler.)
Clients use python-can's ``socketcand`` interface:
``{interface: socketcand, host: 127.0.0.1, port: 29536, channel: <robot id>}``.
A port already in use ends the node with a fatal log and exit status 1.
"""
from __future__ import annotations

import argparse
import sys

import rospy

from ..can.broker import DEFAULT_PORT, HOST, BrokerThread
from ..can.realtime import checked_priority, realtime_other_threads
from . import logbridge


def main() -> None:
    """Run the node."""
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("can_bus")
    logbridge.attach()
    port = int(rospy.get_param("~port", DEFAULT_PORT))
    channels = rospy.get_param("~channels", None)
    try:
        priority = checked_priority(rospy.get_param("~realtime_priority", 7), "~realtime_priority")
    except ValueError as err:
        logbridge.fatal("can_bus: %s", err)
    try:
        broker = BrokerThread(port, channels)
    except OSError as err:
        logbridge.fatal("can_bus: cannot serve on %s:%d: %s", HOST, port, err)
    rospy.on_shutdown(broker.close)
    if priority > 0:
        realtime_other_threads(priority)
    rospy.loginfo("can_bus: socketcand broker on %s:%d, channels %s", HOST, broker.port, channels or "any")
    rospy.spin()
