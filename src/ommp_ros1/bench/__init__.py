"""Benchmarks behind ``python -m ommp_ros1 bench NAME``.

Each module defines ``HELP``, ``register(parser)`` and ``run(args) -> int`` and
prints its figures (medians, and ratios measured in the same run); ``--json``
writes them. Speed targets are checked here, never by timed test assertions.
"""
