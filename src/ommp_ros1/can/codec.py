"""Encode and decode AgileX CAN protocol V2 frames (ROS-free, no bus access).

``encode(msg) -> Frame`` and ``decode(arbitration_id, data) -> message`` map the
dataclasses of :mod:`ommp_ros1.can.frames` to the wire and back. Every frame is
described once, in ``_SPECS``: a big-endian ``struct`` layout plus, per field,
how a value becomes an integer on the wire:

* ``sdk``: the vendor SDK's own rule, ``(int16)(float32(v) * float32(k))``:
  multiply in float32, truncate toward zero (0.251 -> 250, -0.502 -> -501). Used
  for every field the SDK encodes (0x111, 0x221, 0x211 voltage), so our bytes are
  the SDK's for every in-range value. Out of range is clamped, never wrapped.
* ``round``: round to nearest, clamped. Used for feedback fields the SDK never
  encodes (its encoder is a TODO there), so that ``encode(decode(f)) == f``.
* ``int``: an integer quantity (rpm, pulses, temperature), clamped.
* ``byte``: an enumeration, bit field or counter; out of range is a
  :class:`CodecError` (clamping a mode or a bit field would change its meaning).
* ``bool``: 0 or 1.

Older firmware on input (``shared/agilex_protocol.md`` sections 5 and 8):

* control-mode numbering changed (SDK 0.5.0, Nov 2023): ``SystemState.control_mode``
  keeps the raw byte, ``SystemState.can_mode`` tests the one value every firmware
  agrees on (1), and :func:`control_mode_name` names it per numbering.
* error bits moved from b4 (early Scout V2 firmware) to b5: ``error_code`` keeps
  the SDK's ``(b4 << 8) | b5`` and :func:`error_words` takes the ``layout``.
* motor current was decoded unsigned before SDK-CUR (Apr 2024); we decode it
  signed, which gives the same value for every current below 3276.8 A.
* frames shorter than 8 bytes where the manuals give DLC 1 (0x421, 0x131, 0x441,
  0x411) or where only reserved bytes are missing (0x26x b6-7, 0x362 b4-7) decode.
* the battery voltage is read unsigned (the manuals' uint16; the SDK's int16
  differs only above 3276.7 V).
"""
from __future__ import annotations

import math
import struct
from typing import Dict, List, NamedTuple, Tuple, Type

import numpy as np

from ..errors import CodecError
from . import frames as f
from .frames import Frame

_PRECLAMP = 1.0e9  # far beyond every field's range, well inside float32's
_RANGES = {"b": (-0x80, 0x7F), "B": (0, 0xFF), "h": (-0x8000, 0x7FFF),
           "H": (0, 0xFFFF), "i": (-0x80000000, 0x7FFFFFFF)}


class _Spec(NamedTuple):
    """How one message type sits on the wire."""

    cls: type
    name: str  # the CLI / JSON name
    arbitration_id: int  # for per-motor frames, the base id (0x250, 0x260)
    layout: str  # struct format of the data bytes, big-endian
    fields: Tuple[Tuple[str, str, float], ...]  # (field, kind, wire units per SI unit)
    min_length: int  # shortest data accepted on input


def _light(cls: type, name: str, ident: int) -> _Spec:
    return _Spec(cls, name, ident, ">BBBBBxxB",
                 (("enable", "bool", 1), ("front_mode", "byte", 1), ("front_custom", "byte", 1),
                  ("rear_mode", "byte", 1), ("rear_custom", "byte", 1), ("count", "byte", 1)), 8)


def _one_byte(cls: type, name: str, ident: int, field: str) -> _Spec:
    # The SDK sends DLC 8 (b1-7 zero); the manuals show DLC 1, so accept 1 on input.
    return _Spec(cls, name, ident, ">B7x", ((field, "byte", 1),), 1)


_SPEED_FIELDS = (("linear", "sdk", 1000), ("angular", "sdk", 1000),
                 ("lateral", "sdk", 1000), ("steering", "sdk", 1000))

_SPECS: Dict[type, _Spec] = {s.cls: s for s in (
    _Spec(f.MotionCommand, "motion_command", f.MOTION_COMMAND_ID, ">hhhh", _SPEED_FIELDS, 8),
    _one_byte(f.ControlModeCommand, "control_mode", f.CONTROL_MODE_ID, "mode"),
    _light(f.LightCommand, "light_command", f.LIGHT_COMMAND_ID),
    _one_byte(f.BrakeCommand, "brake", f.BRAKE_COMMAND_ID, "mode"),
    _one_byte(f.FaultClear, "fault_clear", f.FAULT_CLEAR_ID, "code"),
    _Spec(f.SystemState, "system_state", f.SYSTEM_STATE_ID, ">BBHHxB",
          (("vehicle_state", "byte", 1), ("control_mode", "byte", 1),
           ("battery_voltage", "sdk", 10), ("error_code", "byte", 1), ("count", "byte", 1)), 8),
    _Spec(f.MotionState, "motion_state", f.MOTION_STATE_ID, ">hhhh", _SPEED_FIELDS, 8),
    _light(f.LightState, "light_state", f.LIGHT_STATE_ID),
    _Spec(f.RcState, "rc_state", f.RC_STATE_ID, ">BbbbbbxB",
          (("switches", "byte", 1), ("stick_right_h", "int", 1), ("stick_right_v", "int", 1),
           ("stick_left_v", "int", 1), ("stick_left_h", "int", 1), ("var_a", "int", 1),
           ("count", "byte", 1)), 8),
    _Spec(f.MotorHighSpeed, "motor_hs", f.MOTOR_HS_BASE_ID, ">hhi",
          (("rpm", "int", 1), ("current", "round", 10), ("pulses", "int", 1)), 8),
    _Spec(f.MotorLowSpeed, "motor_ls", f.MOTOR_LS_BASE_ID, ">HhbBxx",
          (("driver_voltage", "round", 10), ("driver_temperature", "int", 1),
           ("motor_temperature", "int", 1), ("driver_status", "byte", 1)), 6),
    _Spec(f.Odometry, "odometry", f.ODOMETRY_ID, ">ii",
          (("left", "round", 1000), ("right", "round", 1000)), 8),
    _Spec(f.BmsBasic, "bms_basic", f.BMS_BASIC_ID, ">BBhhh",
          (("soc", "byte", 1), ("soh", "byte", 1), ("voltage", "round", 10),
           ("current", "round", 10), ("temperature", "round", 10)), 8),
    _Spec(f.BmsExtended, "bms_extended", f.BMS_EXTENDED_ID, ">BBBB4x",
          (("alarm1", "byte", 1), ("alarm2", "byte", 1), ("warn1", "byte", 1),
           ("warn2", "byte", 1)), 4),
)}

_PER_MOTOR = (f.MotorHighSpeed, f.MotorLowSpeed)
_BY_ID: Dict[int, _Spec] = {s.arbitration_id: s for s in _SPECS.values() if s.cls not in _PER_MOTOR}
for _spec in (_SPECS[f.MotorHighSpeed], _SPECS[f.MotorLowSpeed]):
    for _n in range(1, f.MOTOR_COUNT + 1):
        _BY_ID[_spec.arbitration_id + _n] = _spec
del _spec, _n

#: CLI/JSON name of every message type, including those without a ``_Spec``.
MESSAGE_NAMES: Dict[type, str] = {s.cls: s.name for s in _SPECS.values()}
MESSAGE_NAMES.update({f.VersionRequest: "version_request", f.VersionResponse: "version"})
#: Message type by CLI name (the inverse of :data:`MESSAGE_NAMES`).
MESSAGE_TYPES: Dict[str, type] = {name: cls for cls, name in MESSAGE_NAMES.items()}


def sdk_scale(value: float, factor: float, lo: int = -0x8000, hi: int = 0x7FFF) -> int:
    """Scale ``value`` as the vendor SDK does: float32(value) * float32(factor),
    truncated toward zero, then clamped to [lo, hi] (the SDK would overflow).

    Raises:
        ValueError: ``value`` is NaN.
    """
    if math.isnan(value):
        raise ValueError("NaN cannot be encoded")
    # Pre-clamp so that float32 never overflows; it cannot change a result in [lo, hi].
    value = min(max(float(value), -_PRECLAMP), _PRECLAMP)
    product = float(np.float32(value) * np.float32(factor))
    return int(min(max(math.trunc(product), lo), hi))


def _to_wire(spec: _Spec, field: str, kind: str, factor: float, fmt: str, value) -> int:
    lo, hi = _RANGES[fmt]
    where = f"frame 0x{spec.arbitration_id:03X} ({spec.name}) field {field}"
    try:
        if kind == "bool":
            return 1 if value else 0
        if kind == "byte":
            number = int(value)
            if number != value or not lo <= number <= hi:
                raise CodecError(f"{where}: {value!r} is not an integer in [{lo}, {hi}]")
            return number
        if math.isnan(value):
            raise CodecError(f"{where}: NaN cannot be encoded")
        if kind == "sdk":
            return sdk_scale(value, factor, lo, hi)
        scaled = value * factor
        if math.isinf(scaled):
            return hi if scaled > 0 else lo
        number = round(scaled) if kind == "round" else math.trunc(scaled)
        return int(min(max(number, lo), hi))
    except (TypeError, ValueError) as err:
        if isinstance(err, CodecError):
            raise
        raise CodecError(f"{where}: cannot encode {value!r}: {err}") from err


def _value_formats(layout: str) -> str:
    """The struct codes of ``layout`` that carry a value (skips '>' and padding)."""
    return "".join(c for c in layout if c not in ">x0123456789")


def encode(msg) -> Frame:
    """Encode one message dataclass into the frame the vendor SDK would send.

    Raises:
        CodecError: ``msg`` is no protocol message, or an enumeration, bit field
            or counter is out of its byte range, or a value is NaN.
    """
    if isinstance(msg, f.VersionRequest):
        ident = f.VERSION_REQUEST_MANUAL_ID if msg.manual else f.VERSION_SDK_ID
        return Frame(ident, b"\x01")
    if isinstance(msg, f.VersionResponse):
        return Frame(f.VERSION_SDK_ID, msg.text.encode("ascii", "replace")[:8].ljust(8, b" "))
    spec = _SPECS.get(type(msg))
    if spec is None:
        raise CodecError(f"cannot encode {type(msg).__name__}: not an AgileX V2 message")
    ident = spec.arbitration_id
    if spec.cls in _PER_MOTOR:
        if not 1 <= msg.motor <= f.MOTOR_COUNT:
            raise CodecError(f"frame 0x{ident:03X}+n ({spec.name}): motor {msg.motor!r} not in 1..8")
        ident += msg.motor
    if isinstance(msg, f.LightCommand) and not msg.enable:
        # The SDK zeroes modes and brightness when it hands the lights back.
        msg = f.LightCommand(False, 0, 0, 0, 0, msg.count)
    values = [_to_wire(spec, name, kind, factor, fmt, getattr(msg, name))
              for (name, kind, factor), fmt in zip(spec.fields, _value_formats(spec.layout))]
    return Frame(ident, struct.pack(spec.layout, *values))


def _from_wire(kind: str, factor: float, raw: int):
    if kind == "bool":
        return raw != 0
    if kind in ("sdk", "round"):
        return raw / factor
    return raw


def _decode_version(arbitration_id: int, data: bytes):
    if arbitration_id == f.VERSION_REQUEST_MANUAL_ID:
        return f.VersionRequest(manual=True)
    if len(data) == 1 and data[0] == 0x01:
        return f.VersionRequest()
    return f.VersionResponse(data.decode("ascii", "replace"))


def decode(arbitration_id: int, data: bytes):
    """Decode one received frame into its message dataclass (SI units).

    Args:
        arbitration_id: the 11-bit id.
        data: the data bytes (the DLC is ``len(data)``).

    Raises:
        CodecError: unknown id, more than 8 bytes, or fewer bytes than the
            fields need; the message names the id and the reason.
    """
    data = bytes(data)
    if len(data) > 8:
        raise CodecError(f"frame 0x{arbitration_id:03X}: {len(data)} data bytes, "
                         f"classic CAN carries at most 8")
    if arbitration_id in (f.VERSION_REQUEST_MANUAL_ID, f.VERSION_SDK_ID):
        if not data:
            raise CodecError(f"frame 0x{arbitration_id:03X}: no data bytes, the version frame needs 1")
        return _decode_version(arbitration_id, data)
    spec = _BY_ID.get(arbitration_id)
    if spec is None:
        raise CodecError(f"frame 0x{arbitration_id:03X}: unknown id")
    if len(data) < spec.min_length:
        raise CodecError(f"frame 0x{arbitration_id:03X}: {len(data)} data bytes, "
                         f"{spec.name} needs {spec.min_length}")
    raws = struct.unpack(spec.layout, data.ljust(struct.calcsize(spec.layout), b"\x00"))
    values = {name: _from_wire(kind, factor, raw)
              for (name, kind, factor), raw in zip(spec.fields, raws)}
    if spec.cls in _PER_MOTOR:
        values["motor"] = arbitration_id - spec.arbitration_id
    return spec.cls(**values)


def known_ids() -> List[int]:
    """Every arbitration id :func:`decode` understands, ascending."""
    return sorted(set(_BY_ID) | {f.VERSION_REQUEST_MANUAL_ID, f.VERSION_SDK_ID})


def message_name(msg) -> str:
    """The CLI/JSON name of a message (``motion_state``, ``motor_hs``, ...)."""
    return MESSAGE_NAMES[type(msg)]


def _words(bits: int, table) -> List[str]:
    words = [word for mask, word in table if bits & mask]
    known = 0
    for mask, _ in table:
        known |= mask
    if bits & ~known:
        words.append(f"unknown bits 0x{bits & ~known:04X}")
    return words


def error_words(error_code: int, layout: str = "sdk") -> List[str]:
    """The 0x211 error bits as words, e.g. ``['rc signal lost']``; [] when clear.

    Args:
        error_code: ``SystemState.error_code`` = ``(b4 << 8) | b5``.
        layout: ``'sdk'`` (current firmware, the default), ``'early'`` (2020
            Scout V2: one fault byte in b4) or ``'hunter'`` (Hunter 2.0 sheet).

    Raises:
        ValueError: unknown layout.
    """
    if layout not in f.ERROR_BITS:
        raise ValueError(f"unknown error layout {layout!r}; valid: {sorted(f.ERROR_BITS)}")
    return _words(error_code, f.ERROR_BITS[layout])


def driver_status_words(bits: int) -> List[str]:
    """The 0x26x b5 driver-status bits as words (SDK masks)."""
    return _words(bits, f.DRIVER_STATUS_BITS)


def control_mode_name(mode: int, numbering: str = "sdk") -> str:
    """Name of a 0x211 control-mode byte under a firmware numbering.

    ``numbering``: ``'sdk'`` (SDK >= 0.5.0), ``'v2x'`` (older SDK, 2020 Tracer)
    or ``'hunter'``. Unlisted values give ``'unknown (N)'``.

    Raises:
        ValueError: unknown numbering.
    """
    if numbering not in f.CONTROL_MODE_NAMES:
        raise ValueError(f"unknown numbering {numbering!r}; valid: {sorted(f.CONTROL_MODE_NAMES)}")
    return f.CONTROL_MODE_NAMES[numbering].get(mode, f"unknown ({mode})")


def message_types() -> Tuple[Type, ...]:
    """Every message dataclass :func:`encode` accepts."""
    return tuple(MESSAGE_NAMES)
