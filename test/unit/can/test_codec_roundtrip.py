"""Hypothesis round trips of the codec for every message type."""
from __future__ import annotations

import dataclasses
import math
import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from ommp_ros1.can import codec
from ommp_ros1.can import frames as f

_byte = st.integers(0, 255)
_speed = st.floats(-40.0, 40.0, allow_nan=False)


def _phys(limit: float):
    return st.floats(-limit, limit, allow_nan=False)


STRATEGIES = {
    f.MotionCommand: st.builds(f.MotionCommand, _speed, _speed, _speed, _speed),
    f.MotionState: st.builds(f.MotionState, _speed, _speed, _speed, _speed),
    f.ControlModeCommand: st.builds(f.ControlModeCommand, _byte),
    f.BrakeCommand: st.builds(f.BrakeCommand, _byte),
    f.FaultClear: st.builds(f.FaultClear, _byte),
    f.LightCommand: st.builds(f.LightCommand, st.booleans(), _byte, _byte, _byte, _byte, _byte),
    f.LightState: st.builds(f.LightState, st.booleans(), _byte, _byte, _byte, _byte, _byte),
    f.VersionRequest: st.builds(f.VersionRequest, st.booleans()),
    f.VersionResponse: st.builds(f.VersionResponse, st.text("ABCxyz0123456789._- ", min_size=8,
                                                              max_size=8)),
    f.SystemState: st.builds(f.SystemState, _byte, _byte, st.floats(0.0, 7000.0),
                             st.integers(0, 0xFFFF), _byte),
    f.RcState: st.builds(f.RcState, _byte, *[st.integers(-128, 127)] * 5, _byte),
    f.MotorHighSpeed: st.builds(f.MotorHighSpeed, st.integers(1, 8), st.integers(-40000, 40000),
                                _phys(4000.0), st.integers(-2**32, 2**32)),
    f.MotorLowSpeed: st.builds(f.MotorLowSpeed, st.integers(1, 8), st.floats(0.0, 7000.0),
                               st.integers(-40000, 40000), st.integers(-200, 200), _byte),
    f.Odometry: st.builds(f.Odometry, _phys(3e6), _phys(3e6)),
    f.BmsBasic: st.builds(f.BmsBasic, _byte, _byte, _phys(4000.0), _phys(4000.0), _phys(4000.0)),
    f.BmsExtended: st.builds(f.BmsExtended, _byte, _byte, _byte, _byte),
}
ANY_MESSAGE = st.one_of(*STRATEGIES.values())

# (field -> (wire units per SI unit, wire range, rule)); everything else must come back exactly.
_SCALED = {
    "linear": (1000, (-32768, 32767), "sdk"), "angular": (1000, (-32768, 32767), "sdk"),
    "lateral": (1000, (-32768, 32767), "sdk"), "steering": (1000, (-32768, 32767), "sdk"),
    "battery_voltage": (10, (0, 65535), "sdk"), "current": (10, (-32768, 32767), "round"),
    "driver_voltage": (10, (0, 65535), "round"), "left": (1000, (-2**31, 2**31 - 1), "round"),
    "right": (1000, (-2**31, 2**31 - 1), "round"), "voltage": (10, (-32768, 32767), "round"),
    "temperature": (10, (-32768, 32767), "round"),
}
_INT_RANGES = {"rpm": (-32768, 32767), "pulses": (-2**31, 2**31 - 1),
               "driver_temperature": (-32768, 32767), "motor_temperature": (-128, 127)}


def _float32_reference(value: float, factor: float) -> int:
    """(int16)(float32(v) * float32(k)) derived with struct instead of numpy."""
    as32 = struct.unpack("<f", struct.pack("<f", value))[0]
    product = struct.unpack("<f", struct.pack("<f", as32 * factor))[0]  # exact, then to float32
    return math.trunc(product)


def test_strategies_cover_every_message_type():
    assert set(STRATEGIES) == set(codec.message_types())


@settings(max_examples=2000, deadline=None)
@given(st.floats(-32.7, 32.7, allow_nan=False))
def test_sdk_scale_matches_an_independent_float32_derivation(value):
    assert codec.sdk_scale(value, 1000) == _float32_reference(value, 1000)


def _check_field(name, sent, got):
    if name in _SCALED:
        factor, (lo, hi), rule = _SCALED[name]
        wire = min(max(sent * factor, lo), hi)
        back = got * factor
        if rule == "sdk":  # truncation toward zero: never larger in magnitude, < 1 unit short
            assert abs(back) <= abs(wire) + 1e-6 * max(1.0, abs(wire)), name
            assert abs(wire - back) < 1 + 1e-6 * max(1.0, abs(wire)), name
        else:
            assert abs(wire - back) <= 0.5 + 1e-6 * max(1.0, abs(wire)), name
    elif name in _INT_RANGES:
        lo, hi = _INT_RANGES[name]
        assert got == min(max(sent, lo), hi), name
    else:
        assert got == sent, name


@settings(max_examples=1500, deadline=None)
@given(ANY_MESSAGE)
def test_decode_of_encode_returns_the_message_within_one_wire_unit(msg):
    frame = codec.encode(msg)
    assert 0 < len(frame.data) <= 8
    back = codec.decode(*frame)
    assert type(back) is type(msg)
    if isinstance(msg, f.LightCommand) and not msg.enable:
        msg = f.LightCommand(False, 0, 0, 0, 0, msg.count)  # the SDK zeroes these
    for field in dataclasses.fields(msg):
        _check_field(field.name, getattr(msg, field.name), getattr(back, field.name))


@settings(max_examples=1500, deadline=None)
@given(ident=st.sampled_from([i for i in codec.known_ids() if i != 0x4A1]),
       data=st.binary(min_size=8, max_size=8))
def test_encode_of_decode_gives_back_the_payload(ident, data):
    msg = codec.decode(ident, data)
    frame = codec.encode(msg)
    assert frame.arbitration_id == ident
    if isinstance(msg, f.VersionRequest):
        return
    if isinstance(msg, (f.MotionCommand, f.MotionState, f.SystemState)):
        # SDK truncation: a decoded value may re-encode one unit nearer zero.
        layout = ">hhhh" if not isinstance(msg, f.SystemState) else ">xxHxxxx"
        sent = struct.unpack(layout, data)
        again = struct.unpack(layout, frame.data)
        assert all(abs(a) <= abs(s) and abs(s - a) <= 1 for s, a in zip(sent, again))
        if isinstance(msg, f.SystemState):  # the other bytes exactly, reserved b6 zero
            assert [frame.data[i] for i in (0, 1, 4, 5, 6, 7)] == [*data[0:2], *data[4:6], 0, data[7]]
        return
    assert frame.data == _expected_payload(ident, data)


def _expected_payload(ident: int, data: bytes) -> bytes:
    """``data`` as the encoder writes it back: reserved bytes zero, flags normalised."""
    out = bytearray(data)
    reserved = set()
    if ident in (f.LIGHT_COMMAND_ID, f.LIGHT_STATE_ID):
        reserved = {5, 6}
        out[0] = 1 if data[0] else 0
        if ident == f.LIGHT_COMMAND_ID and not data[0]:
            reserved |= {1, 2, 3, 4}  # the SDK zeroes modes when it hands the lights back
    elif ident == f.RC_STATE_ID:
        reserved = {6}
    elif 0x261 <= ident <= 0x268:
        reserved = {6, 7}
    elif ident == f.BMS_EXTENDED_ID:
        reserved = {4, 5, 6, 7}
    elif ident in (f.CONTROL_MODE_ID, f.BRAKE_COMMAND_ID, f.FAULT_CLEAR_ID):
        reserved = set(range(1, 8))
    for i in reserved:
        out[i] = 0
    return bytes(out)


@settings(max_examples=300, deadline=None)
@given(ANY_MESSAGE)
def test_encode_is_deterministic(msg):
    assert codec.encode(msg) == codec.encode(msg)
