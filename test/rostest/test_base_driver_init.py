#!/usr/bin/env python3
"""rostest: a base_driver whose bus never appears logs a fatal error naming the channel and exits."""
import time
import unittest

import rosnode
import rospy
import rostest
from rosgraph_msgs.msg import Log


class InitFailureTest(unittest.TestCase):
    def test_fatal_names_the_channel_and_the_node_exits(self):
        fatal = []
        # /rosout itself: the aggregating rosout node is not guaranteed to run under rostest here
        rospy.Subscriber("/rosout", Log, lambda m: fatal.append(m.msg) if m.level == Log.FATAL else None)
        end = time.monotonic() + 30.0
        while not fatal and time.monotonic() < end:
            time.sleep(0.05)
        self.assertTrue(fatal, "no fatal log from base_driver")
        self.assertIn("socketcand r9@127.0.0.1:29619: did not appear within 4 s", fatal[0])
        end = time.monotonic() + 10.0
        while "/r9/base_driver" in rosnode.get_node_names() and time.monotonic() < end:
            time.sleep(0.1)
        self.assertNotIn("/r9/base_driver", rosnode.get_node_names())


if __name__ == "__main__":
    rospy.init_node("test_base_driver_init")
    rostest.rosrun("ommp_ros1", "test_base_driver_init", InitFailureTest)
