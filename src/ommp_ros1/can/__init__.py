"""CAN support for AGILE·X-style bases (protocol V2).

The codec (:mod:`.frames` value types, :mod:`.codec` encode/decode) is ROS-free
and bus-free; the driver, fake base and buses build on it. The codec names are
re-exported here so callers can write ``from ommp_ros1.can import encode``.
"""
from __future__ import annotations

from .codec import (control_mode_name, decode, driver_status_words, encode, error_words,
                    message_name, sdk_scale)
from .frames import (BmsBasic, BmsExtended, BrakeCommand, ControlModeCommand, FaultClear,
                     Frame, LightCommand, LightState, MotionCommand, MotionState,
                     MotorHighSpeed, MotorLowSpeed, Odometry, RcState, SystemState,
                     VersionRequest, VersionResponse)
from ..errors import CodecError

__all__ = [
    "BmsBasic", "BmsExtended", "BrakeCommand", "CodecError", "ControlModeCommand",
    "FaultClear", "Frame", "LightCommand", "LightState", "MotionCommand", "MotionState",
    "MotorHighSpeed", "MotorLowSpeed", "Odometry", "RcState", "SystemState",
    "VersionRequest", "VersionResponse", "control_mode_name", "decode",
    "driver_status_words", "encode", "error_words", "message_name", "sdk_scale",
]
