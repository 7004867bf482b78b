"""The AgileX CAN protocol V2 frames as value types (one frozen dataclass per frame).

Fields are in SI units (m, m/s, rad, rad/s, V, A, degC); the wire scaling lives
in :mod:`ommp_ros1.can.codec`. Identifiers and layouts follow the vendor SDK
(agilexrobotics/ugv_sdk, ``agilex_protocol_v2.h``); see ``shared/agilex_protocol.md``.
Enumerations and bit masks are named here once so that the driver, the fake
base and the diagnostics decode them the same way.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

# --- frame identifiers (11-bit standard ids) ---------------------------------
MOTION_COMMAND_ID = 0x111
LIGHT_COMMAND_ID = 0x121
BRAKE_COMMAND_ID = 0x131
VERSION_REQUEST_MANUAL_ID = 0x411  # manuals and pyagxrobots
VERSION_SDK_ID = 0x4A1  # the SDK's request and its ASCII reply share this id
CONTROL_MODE_ID = 0x421
FAULT_CLEAR_ID = 0x441
SYSTEM_STATE_ID = 0x211
MOTION_STATE_ID = 0x221
LIGHT_STATE_ID = 0x231
RC_STATE_ID = 0x241
MOTOR_HS_BASE_ID = 0x250  # motor n (1..8) reports on 0x250 + n
MOTOR_LS_BASE_ID = 0x260  # motor n (1..8) reports on 0x260 + n
ODOMETRY_ID = 0x311
BMS_BASIC_ID = 0x361
BMS_EXTENDED_ID = 0x362
MOTOR_COUNT = 8

# --- enumerations ------------------------------------------------------------
MODE_STANDBY = 0x00
MODE_CAN = 0x01  # the only control-mode value every firmware numbers alike
VEHICLE_NORMAL = 0x00
VEHICLE_ESTOP = 0x01
VEHICLE_EXCEPTION = 0x02
BRAKE_RELEASE = 0
BRAKE_LOCK = 1
LIGHT_OFF, LIGHT_ON, LIGHT_BREATH, LIGHT_CUSTOM = 0, 1, 2, 3
FAULT_CLEAR_ALL = 0x00

#: Control-mode numbering per firmware generation (0x211 b1).
CONTROL_MODE_NAMES = {
    # ugv_sdk >= 0.5.0 (Nov 2023) and Ranger Mini 2
    "sdk": {0: "standby", 1: "can", 2: "uart", 3: "rc"},
    # ugv_sdk v2.x branch and the 2020 Tracer manual
    "v2x": {0: "rc", 1: "can", 2: "uart"},
    # Hunter 2.0 protocol sheet v2.1
    "hunter": {0: "standby", 1: "can", 2: "rc"},
}

#: 0x211 error-code bits, as ``(b4 << 8) | b5``, per firmware layout.
ERROR_BITS = {
    # current SDK masks (agilex_message.h)
    "sdk": (
        (0x0001, "battery under-voltage fault"),
        (0x0002, "battery under-voltage warning"),
        (0x0004, "rc signal lost"),
        (0x0008, "motor 1 communication fault"),
        (0x0010, "motor 2 communication fault"),
        (0x0020, "motor 3 communication fault"),
        (0x0040, "motor 4 communication fault"),
        (0x0080, "steering encoder fault"),
        (0x0100, "motor driver error"),
        (0x0200, "host communication fault"),
    ),
    # early Scout V2 manual (2020): one fault byte in b4, b5 reserved
    "early": (
        (0x0100, "battery under-voltage fault"),
        (0x0200, "battery under-voltage warning"),
        (0x0400, "rc signal lost"),
    ),
    # Hunter 2.0 protocol sheet v2.1
    "hunter": (
        (0x0001, "battery under-voltage fault"),
        (0x0008, "steering driver communication fault"),
        (0x0010, "rear-right driver communication fault"),
        (0x0020, "rear-left driver communication fault"),
        (0x0040, "driver over-temperature"),
        (0x0080, "driver over-current"),
        (0x0200, "steering encoder offline"),
        (0x0400, "rc signal lost"),
        (0x1000, "host communication fault"),
        (0x4000, "driver error"),
    ),
}

#: 0x26x b5 driver-status bits (SDK masks). Hunter gives bit 6 the opposite sense.
DRIVER_STATUS_BITS = (
    (0x01, "supply voltage low"),
    (0x02, "motor over-temperature"),
    (0x04, "driver over-current"),
    (0x08, "driver over-temperature"),
    (0x10, "sensor fault"),
    (0x20, "driver fault"),
    (0x40, "driver enabled"),
    (0x80, "driver reset"),
)

#: RC switch codes (0x241 b0, two bits per switch) to positions.
RC_SWITCH_POSITIONS = {0b10: "up", 0b01: "middle", 0b11: "down"}


class Frame(NamedTuple):
    """One CAN frame: 11-bit id and 0..8 data bytes."""

    arbitration_id: int
    data: bytes


# --- host -> base --------------------------------------------------------------
@dataclass(frozen=True)
class MotionCommand:
    """0x111. linear [m/s], angular [rad/s, CCW +], lateral [m/s], steering [rad]."""

    linear: float
    angular: float
    lateral: float = 0.0
    steering: float = 0.0


@dataclass(frozen=True)
class ControlModeCommand:
    """0x421. mode: 0 standby, 1 CAN command mode (2 UART on some bases)."""

    mode: int


@dataclass(frozen=True)
class LightCommand:
    """0x121. enable: host controls the lights; modes 0 off/1 on/2 breath/3 custom;
    custom brightness 0..100 [%]; count: rolling counter 0..255."""

    enable: bool
    front_mode: int
    front_custom: int
    rear_mode: int
    rear_custom: int
    count: int = 0


@dataclass(frozen=True)
class BrakeCommand:
    """0x131. mode: 0 release, 1 lock."""

    mode: int


@dataclass(frozen=True)
class FaultClear:
    """0x441. code: 0 clear all, n clear motor n (Scout/Tracer; Hunter codes differ)."""

    code: int


@dataclass(frozen=True)
class VersionRequest:
    """0x4A1 ``01`` as the SDK sends it; ``manual=True`` gives 0x411 as the manuals do."""

    manual: bool = False


# --- base -> host --------------------------------------------------------------
@dataclass(frozen=True)
class SystemState:
    """0x211. battery_voltage [V]; error_code = (b4 << 8) | b5; count 0..255.

    control_mode numbering depends on firmware (see :data:`CONTROL_MODE_NAMES`);
    only 1 (CAN command mode) means the same everywhere, hence :attr:`can_mode`.
    """

    vehicle_state: int
    control_mode: int
    battery_voltage: float
    error_code: int
    count: int = 0

    @property
    def can_mode(self) -> bool:
        """True when the base obeys 0x111 (control mode 1 on every firmware)."""
        return self.control_mode == MODE_CAN


@dataclass(frozen=True)
class MotionState:
    """0x221. linear [m/s], angular [rad/s], lateral [m/s], steering [rad]."""

    linear: float
    angular: float
    lateral: float = 0.0
    steering: float = 0.0


@dataclass(frozen=True)
class LightState:
    """0x231, the layout of 0x121."""

    enable: bool
    front_mode: int
    front_custom: int
    rear_mode: int
    rear_custom: int
    count: int = 0


@dataclass(frozen=True)
class RcState:
    """0x241. switches: raw b0 (see :meth:`switch`); sticks and knob int8 (-100..100)."""

    switches: int
    stick_right_h: int
    stick_right_v: int
    stick_left_v: int
    stick_left_h: int
    var_a: int
    count: int = 0

    def switch(self, name: str) -> str:
        """Position of switch ``name`` ('swa'..'swd'): 'up', 'middle', 'down' or 'unknown'."""
        shift = {"swa": 0, "swb": 2, "swc": 4, "swd": 6}[name]
        return RC_SWITCH_POSITIONS.get((self.switches >> shift) & 0b11, "unknown")


@dataclass(frozen=True)
class MotorHighSpeed:
    """0x251..0x258. motor 1..8; rpm [1/min]; current [A]; pulses [encoder counts]."""

    motor: int
    rpm: int
    current: float
    pulses: int


@dataclass(frozen=True)
class MotorLowSpeed:
    """0x261..0x268. motor 1..8; driver_voltage [V]; temperatures [degC]; status bits."""

    motor: int
    driver_voltage: float
    driver_temperature: int
    motor_temperature: int
    driver_status: int


@dataclass(frozen=True)
class Odometry:
    """0x311. Cumulative wheel distances left, right [m] (1 mm on the wire)."""

    left: float
    right: float


@dataclass(frozen=True)
class BmsBasic:
    """0x361. soc, soh [%]; voltage [V, 0.1 V units]; current [A]; temperature [degC]."""

    soc: int
    soh: int
    voltage: float
    current: float
    temperature: float


@dataclass(frozen=True)
class BmsExtended:
    """0x362. Alarm and warning bytes (bit masks per the SDK)."""

    alarm1: int
    alarm2: int
    warn1: int
    warn2: int


@dataclass(frozen=True)
class VersionResponse:
    """0x4A1 reply as the SDK reads it: 8 ASCII characters of the version text."""

    text: str
