"""The package's exception taxonomy.

Every failure the core can report is one of these types, so that nodes catch
exactly what they can handle (and fail safe), and tests can match on type.
Bad arguments that are plain programming errors stay ``ValueError``/``TypeError``.
Library errors are wrapped with ``raise X(...) from err`` so the cause is kept.
"""
from __future__ import annotations


class OmmpError(Exception):
    """Base class of every error raised on purpose by ommp_ros1."""


class ConfigError(OmmpError, ValueError):
    """A parameter file or dictionary is malformed, has unknown keys or bad values."""


class MapError(OmmpError, ValueError):
    """A map file (map_server YAML + image, or MovingAI .map) cannot be used."""


class ScenarioError(OmmpError, ValueError):
    """A robots file does not fit its map: bad pose, collision, duplicate id, count."""


class PlannerError(OmmpError):
    """The global planner could not produce a path for one robot."""

    def __init__(self, message: str, robot: str = "", cell: tuple = ()) -> None:
        super().__init__(message)
        self.robot = robot
        self.cell = cell


class StartOccupied(PlannerError):
    """The start lies in an obstacle of the configuration space."""


class GoalOccupied(PlannerError):
    """The goal lies in an obstacle of the configuration space."""


class OutsideMap(PlannerError):
    """The start or goal lies outside the map."""


class NoPathFound(PlannerError):
    """Start and goal are free but not connected in the configuration space."""


class FitError(PlannerError):
    """Curve fitting did not become collision-free within its bounded rounds."""


class PlanningTimeout(PlannerError):
    """A search exceeded its time budget."""


class PlanningCancelled(PlannerError):
    """A search was cancelled by its caller."""


class MpcError(OmmpError):
    """The local planner could not produce a trajectory."""


class SolverFailed(MpcError):
    """The NLP solver returned without a usable solution."""

    def __init__(self, message: str, status: str = "") -> None:
        super().__init__(message)
        self.status = status


class InvalidState(MpcError, ValueError):
    """An input state (odometry, path, obstacle) is non-finite or malformed."""


class CodecError(OmmpError, ValueError):
    """A CAN frame cannot be encoded or decoded."""


class DriverError(OmmpError):
    """Base class of base-driver failures."""


class DriverInitError(DriverError):
    """The bus could not be opened or the base never answered."""


class DriverIOError(DriverError):
    """Sending to or receiving from the bus failed."""


class DriverTimeout(DriverError):
    """Feedback from the base stopped arriving."""
