"""ROS 1 adapters: the only sub-package that imports rospy and message types.

Each node module has a ``main()`` that reads parameters, builds the core
objects from ``ommp_ros1`` and wires topics and timers; conversions between
messages and core types live in ``conversions``.
"""
