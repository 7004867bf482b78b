"""Route the core's ``logging`` records to rosout, so core messages reach /rosout."""
from __future__ import annotations

import logging


def attach(level: int = logging.INFO) -> None:
    """Give the ``ommp_ros1`` logger the handlers rospy installed on ``rosout``.

    Call after ``rospy.init_node``: rospy configures the ``rosout`` logger then.
    """
    package = logging.getLogger("ommp_ros1")
    package.setLevel(level)
    for handler in logging.getLogger("rosout").handlers:
        if handler not in package.handlers:
            package.addHandler(handler)
    package.propagate = False


def fatal(message: str, *args) -> None:
    """Log ``message`` as fatal and end the node with exit status 1.

    rosout publishes from a queue, so the node waits a moment first; otherwise a
    node that dies at start-up would leave no trace on /rosout.
    """
    import sys
    import time

    import rospy

    rospy.logfatal(message, *args)
    time.sleep(0.5)
    sys.exit(1)
