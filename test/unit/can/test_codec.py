"""Codec against frames derived by hand from shared/agilex_protocol.md (big-endian, SDK scaling)."""
from __future__ import annotations

import math

import pytest

from ommp_ros1.can import codec
from ommp_ros1.can.frames import (BmsBasic, BmsExtended, BrakeCommand, ControlModeCommand,
                                  FaultClear, Frame, LightCommand, LightState, MotionCommand,
                                  MotionState, MotorHighSpeed, MotorLowSpeed, Odometry, RcState,
                                  SystemState, VersionRequest, VersionResponse)
from ommp_ros1.errors import CodecError


def _hex(frame: Frame) -> str:
    return f"{frame.arbitration_id:03X}#{frame.data.hex().upper()}"


# §8.2: float32(v) * float32(1000) truncated toward zero (not rounded).
@pytest.mark.parametrize("value, raw", [
    (0.5235, 523), (0.251, 250), (-0.502, -501), (1.004, 1003), (-2.001, -2000),
    (0.9999, 999), (0.3, 300), (-0.7, -700), (-1.2, -1200), (0.0, 0), (-0.0, 0),
    (1.5, 1500), (32.767, 32766), (-32.768, -32768),
])
def test_sdk_truncation_examples(value, raw):
    assert codec.sdk_scale(value, 1000) == raw
    frame = codec.encode(MotionCommand(value, 0.0))
    assert int.from_bytes(frame.data[0:2], "big", signed=True) == raw


@pytest.mark.parametrize("value, raw", [
    (32.768, 32767), (40.0, 32767), (1e300, 32767), (math.inf, 32767),
    (-32.769, -32768), (-40.0, -32768), (-1e300, -32768), (-math.inf, -32768),
])
def test_out_of_range_speeds_clamp_never_wrap(value, raw):
    frame = codec.encode(MotionCommand(0.0, value, value, value))
    words = [int.from_bytes(frame.data[i:i + 2], "big", signed=True) for i in (2, 4, 6)]
    assert words == [raw, raw, raw]


def test_nan_is_rejected_naming_the_field():
    with pytest.raises(CodecError, match=r"0x111.*angular.*NaN"):
        codec.encode(MotionCommand(0.0, math.nan))


def test_truncation_differs_from_rounding_on_the_mm_grid():
    # The note counts 42 of 6001 mm-grid values in +-3 m/s that truncate one unit short.
    short = sum(1 for mm in range(-3000, 3001) if codec.sdk_scale(mm / 1000, 1000) != mm)
    assert short == 42


@pytest.mark.parametrize("msg, wire", [
    # 0.5 m/s = 500 = 0x01F4; 0.251 rad/s -> 250 = 0x00FA
    (MotionCommand(0.5, 0.251), "111#01F400FA00000000"),
    # -0.502 -> -501 = 0xFE0B; lateral 1.004 -> 1003 = 0x03EB; steering -2.001 -> -2000 = 0xF830
    (MotionCommand(-0.502, 0.0, 1.004, -2.001), "111#FE0B000003EBF830"),
    (ControlModeCommand(1), "421#0100000000000000"),
    (ControlModeCommand(0), "421#0000000000000000"),
    (LightCommand(True, 3, 50, 1, 0, count=9), "121#0103320100000009"),
    # enable = 0 hands the lights back: the SDK zeroes modes and brightness.
    (LightCommand(False, 3, 50, 1, 80, count=255), "121#00000000000000FF"),
    (BrakeCommand(1), "131#0100000000000000"),
    (BrakeCommand(0), "131#0000000000000000"),
    (FaultClear(0), "441#0000000000000000"),
    (FaultClear(3), "441#0300000000000000"),
    (VersionRequest(), "4A1#01"),
    (VersionRequest(manual=True), "411#01"),
])
def test_host_to_base_frames(msg, wire):
    assert _hex(codec.encode(msg)) == wire


@pytest.mark.parametrize("wire, expected", [
    # normal, CAN mode, 25.3 V = 253 = 0x00FD, error 0x0104, b6 reserved, count 7
    ("211#000100FD01040007", SystemState(0, 1, 25.3, 0x0104, 7)),
    ("211#01030104000200FF", SystemState(1, 3, 26.0, 0x0002, 255)),
    # 0x01F4 = 500 mm/s, 0x012C = 300 mrad/s, 0xFF38 = -200, 0x8000 = -32768
    ("221#01F4012CFF388000", MotionState(0.5, 0.3, -0.2, -32.768)),
    ("231#0102640300000011", LightState(True, 2, 100, 3, 0, 17)),
    # SWA 10 up, SWB 01 middle, SWC 11 down, SWD 10 up = 0b10_11_01_10 = 0xB6
    ("241#B69C64FB05320009", RcState(0xB6, -100, 100, -5, 5, 50, 9)),
    # motor 3: -1200 rpm = 0xFB50, -2.5 A = -25 = 0xFFE7, -123456 pulses = 0xFFFE1DC0
    ("253#FB50FFE7FFFE1DC0", MotorHighSpeed(3, -1200, -2.5, -123456)),
    ("258#7FFF7FFF7FFFFFFF", MotorHighSpeed(8, 32767, 3276.7, 2**31 - 1)),
    # motor 2: 24.1 V = 241 = 0x00F1, 35 degC, motor -5 degC = 0xFB, status 0x40 enabled
    ("262#00F10023FB400000", MotorLowSpeed(2, 24.1, 35, -5, 0x40)),
    # 1234 mm = 0x000004D2, -5678 mm = 0xFFFFE9D2
    ("311#000004D2FFFFE9D2", Odometry(1.234, -5.678)),
    # 80 %, 99 %, 25.6 V = 0x0100, -3.2 A = 0xFFE0, 27.5 degC = 0x0113
    ("361#50630100FFE00113", BmsBasic(80, 99, 25.6, -3.2, 27.5)),
    ("362#0102030400000000", BmsExtended(1, 2, 3, 4)),
])
def test_base_to_host_frames_decode_and_encode(wire, expected):
    ident, data = wire.split("#")
    decoded = codec.decode(int(ident, 16), bytes.fromhex(data))
    assert decoded == expected
    assert _hex(codec.encode(expected)) == wire


@pytest.mark.parametrize("wire, expected", [
    ("111#01F400FA00000000", MotionCommand(0.5, 0.25)),
    ("121#0103320100000009", LightCommand(True, 3, 50, 1, 0, 9)),
    ("421#0100000000000000", ControlModeCommand(1)),
    ("131#01", BrakeCommand(1)),
    ("441#00", FaultClear(0)),
    ("4A1#01", VersionRequest()),
    ("411#01", VersionRequest(manual=True)),
    ("4A1#53636F7574563200", VersionResponse("ScoutV2\x00")),
])
def test_sniffed_command_frames_decode(wire, expected):
    ident, data = wire.split("#")
    assert codec.decode(int(ident, 16), bytes.fromhex(data)) == expected


def test_system_state_reserved_byte6_is_ignored():
    # b6 is reserved (Hunter: brake state); the encoder writes 0 there.
    assert codec.decode(0x211, bytes.fromhex("0103010400020AFF")) == SystemState(1, 3, 26.0, 2, 255)


def test_every_motor_id_decodes_its_motor_number():
    for n in range(1, 9):
        assert codec.decode(0x250 + n, bytes(8)).motor == n
        assert codec.decode(0x260 + n, bytes(8)).motor == n
        assert codec.encode(MotorHighSpeed(n, 0, 0.0, 0)).arbitration_id == 0x250 + n
        assert codec.encode(MotorLowSpeed(n, 0.0, 0, 0, 0)).arbitration_id == 0x260 + n


@pytest.mark.parametrize("motor", [0, 9, -1])
def test_motor_number_out_of_range_is_rejected(motor):
    with pytest.raises(CodecError, match=f"motor {motor}"):
        codec.encode(MotorHighSpeed(motor, 0, 0.0, 0))


# --- older firmware variants -----------------------------------------------------
def test_manual_dlc1_control_mode_and_fault_clear_decode():
    assert codec.decode(0x421, b"\x01") == ControlModeCommand(1)
    assert codec.decode(0x441, b"\x02") == FaultClear(2)


def test_low_speed_frame_without_reserved_bytes_decodes():
    assert codec.decode(0x261, bytes.fromhex("00F00019FA10")) == MotorLowSpeed(1, 24.0, 25, -6, 0x10)


def test_control_mode_numbering_per_firmware():
    # 0 means standby today, RC on the v2.x SDK / 2020 Tracer; 1 is CAN everywhere.
    assert codec.control_mode_name(0) == "standby"
    assert codec.control_mode_name(0, "v2x") == "rc"
    assert codec.control_mode_name(2, "hunter") == "rc"
    assert codec.control_mode_name(3) == "rc"
    assert all(codec.control_mode_name(1, n) == "can" for n in ("sdk", "v2x", "hunter"))
    assert codec.control_mode_name(7) == "unknown (7)"
    assert SystemState(0, 1, 24.0, 0).can_mode and not SystemState(0, 3, 24.0, 0).can_mode
    with pytest.raises(ValueError, match="numbering 'x'"):
        codec.control_mode_name(0, "x")


def test_error_bits_sdk_layout():
    state = codec.decode(0x211, bytes.fromhex("0201010000040000"))
    assert state.error_code == 0x0004
    assert codec.error_words(state.error_code) == ["rc signal lost"]
    assert codec.error_words(0x0301) == [
        "battery under-voltage fault", "motor driver error", "host communication fault"]
    assert codec.error_words(0) == []
    assert codec.error_words(0x8000) == ["unknown bits 0x8000"]


def test_error_bits_early_firmware_in_b4():
    # Early Scout V2: the battery fault is b4 bit 0, which the SDK reads as 0x0100.
    state = codec.decode(0x211, bytes.fromhex("0001010001000000"))
    assert codec.error_words(state.error_code, "early") == ["battery under-voltage fault"]
    assert codec.error_words(0x0600, "early") == ["battery under-voltage warning", "rc signal lost"]
    assert codec.error_words(0x1000, "hunter") == ["host communication fault"]
    with pytest.raises(ValueError, match="layout 'v9'"):
        codec.error_words(1, "v9")


def test_motor_current_unsigned_era_values_decode_the_same():
    # Before 2024 the SDK read the current unsigned; every value below 3276.8 A agrees.
    assert codec.decode(0x251, bytes.fromhex("0000012C00000000")).current == pytest.approx(30.0)
    # the current SDK reads it signed
    assert codec.decode(0x251, bytes.fromhex("0000FF9C00000000")).current == pytest.approx(-10.0)


def test_driver_status_words():
    assert codec.driver_status_words(0x41) == ["supply voltage low", "driver enabled"]
    assert codec.driver_status_words(0x10) == ["sensor fault"]
    assert codec.driver_status_words(0) == []


def test_rc_switch_positions():
    rc = RcState(0xB6, 0, 0, 0, 0, 0)
    assert [rc.switch(s) for s in ("swa", "swb", "swc", "swd")] == ["up", "middle", "down", "up"]
    assert RcState(0, 0, 0, 0, 0, 0).switch("swa") == "unknown"


# --- failure paths ---------------------------------------------------------------------
@pytest.mark.parametrize("ident, data, pattern", [
    (0x123, bytes(8), r"frame 0x123: unknown id"),
    (0x151, bytes(8), r"frame 0x151: unknown id"),  # a V1 base
    (0x221, bytes(5), r"frame 0x221: 5 data bytes, motion_state needs 8"),
    (0x211, bytes(7), r"frame 0x211: 7 data bytes, system_state needs 8"),
    (0x254, b"", r"frame 0x254: 0 data bytes, motor_hs needs 8"),
    (0x264, bytes(5), r"frame 0x264: 5 data bytes, motor_ls needs 6"),
    (0x421, b"", r"frame 0x421: 0 data bytes, control_mode needs 1"),
    (0x4A1, b"", r"frame 0x4A1: no data bytes"),
    (0x311, bytes(9), r"frame 0x311: 9 data bytes, classic CAN carries at most 8"),
])
def test_bad_frames_raise_codec_error_naming_id_and_reason(ident, data, pattern):
    with pytest.raises(CodecError, match=pattern):
        codec.decode(ident, data)


@pytest.mark.parametrize("msg, pattern", [
    (ControlModeCommand(256), r"0x421 \(control_mode\) field mode: 256 is not an integer in \[0, 255\]"),
    (ControlModeCommand(-1), r"field mode: -1"),
    (FaultClear(1.5), r"field code: 1.5"),
    (LightCommand(True, 1, 1, 1, 1, count=256), r"field count: 256"),
    (SystemState(0, 1, 24.0, 0x10000), r"field error_code"),
    (MotionCommand("fast", 0.0), r"field linear: cannot encode 'fast'"),
])
def test_encoding_bad_values_raises_naming_the_field(msg, pattern):
    with pytest.raises(CodecError, match=pattern):
        codec.encode(msg)


def test_encoding_a_foreign_object_raises():
    with pytest.raises(CodecError, match="cannot encode dict"):
        codec.encode({"linear": 1.0})


def test_feedback_physical_values_clamp():
    frame = codec.encode(MotorHighSpeed(1, 10**6, -1e9, -(2**40)))
    assert frame.data.hex().upper() == "7FFF800080000000"
    assert codec.encode(SystemState(0, 1, -5.0, 0)).data[2:4] == b"\x00\x00"
    assert codec.encode(Odometry(1e12, -1e12)).data.hex().upper() == "7FFFFFFF80000000"


def test_known_ids_and_names_cover_the_issue_list():
    ids = set(codec.known_ids())
    expected = {0x111, 0x121, 0x131, 0x211, 0x221, 0x231, 0x241, 0x311, 0x361, 0x362,
                0x411, 0x421, 0x441, 0x4A1} | set(range(0x251, 0x259)) | set(range(0x261, 0x269))
    assert ids == expected
    assert codec.message_name(MotorLowSpeed(1, 0, 0, 0, 0)) == "motor_ls"
    assert codec.MESSAGE_TYPES["odometry"] is Odometry
