"""``python -m ommp_ros1``: the ROS-free command line."""
import sys

from .cli import main

sys.exit(main())
