"""catkin's Python setup: the ommp_ros1 package lives under src/."""
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=[
        "ommp_ros1",
        "ommp_ros1.bench",
        "ommp_ros1.cli",
        "ommp_ros1.ros",
    ],
    package_dir={"": "src"},
))
