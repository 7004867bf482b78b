"""ommp_ros1: OM-MP multi-robot motion planning for differential-drive fleets.

The package's core (everything outside ``ommp_ros1.ros``) is ROS-free: numpy
arrays, dataclasses and plain functions, run unchanged by the ROS nodes, the
lockstep simulator, the tests and the benchmarks.
"""
__version__ = "0.1.0"
