"""``can_bus``: the loopback CAN bus (socketcand-protocol broker) for machines without SocketCAN.

Parameters (private):
    ~port (int, 29536): TCP port on 127.0.0.1 (the broker never binds anything else).
    ~channels (list of str, optional): the channel names clients may open, one per
        robot (default: any name).
Clients use python-can's ``socketcand`` interface:
``{interface: socketcand, host: 127.0.0.1, port: 29536, channel: <robot id>}``.
A port already in use ends the node with a fatal log and exit status 1.
"""
from __future__ import annotations

import argparse
import sys

import rospy

from ..can.broker import DEFAULT_PORT, HOST, BrokerThread
from . import logbridge


def main() -> None:
    """Run the node."""
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("can_bus")
    logbridge.attach()
    port = int(rospy.get_param("~port", DEFAULT_PORT))
    channels = rospy.get_param("~channels", None)
    try:
        broker = BrokerThread(port, channels)
    except OSError as err:
        logbridge.fatal("can_bus: cannot serve on %s:%d: %s", HOST, port, err)
    rospy.on_shutdown(broker.close)
    rospy.loginfo("can_bus: socketcand broker on %s:%d, channels %s", HOST, broker.port, channels or "any")
    rospy.spin()
