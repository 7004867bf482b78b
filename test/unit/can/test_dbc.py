"""drivers/agilex_v2.dbc read by cantools agrees with the codec, frame by frame."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import cantools
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ommp_ros1.can import codec
from ommp_ros1.can.frames import (BmsBasic, BmsExtended, BrakeCommand, ControlModeCommand,
                                  FaultClear, LightCommand, LightState, MotionCommand,
                                  MotionState, MotorHighSpeed, MotorLowSpeed, Odometry, RcState,
                                  SystemState)

DBC = Path(__file__).resolve().parents[3] / "drivers" / "agilex_v2.dbc"
# 0x4A1 carries the SDK's version request and ASCII reply (8 raw bytes in the DBC).
_COMPARED_IDS = [i for i in codec.known_ids() if i not in (0x4A1, 0x411)]

SAMPLES = [
    MotionCommand(0.5, 0.251, -0.502, 1.004), MotionCommand(-1.5, -0.5235),
    ControlModeCommand(1), LightCommand(True, 3, 55, 2, 0, 12), BrakeCommand(1), FaultClear(4),
    SystemState(1, 3, 25.3, 0x0204, 200), MotionState(-0.3, 0.7, 0.0, -0.2),
    LightState(True, 1, 0, 3, 100, 1), RcState(0xB6, -100, 100, 3, -3, 40, 5),
    MotorHighSpeed(1, 3000, 12.3, -987654), MotorHighSpeed(8, -5, -0.1, 7),
    MotorLowSpeed(4, 24.8, 41, -7, 0x41), MotorLowSpeed(5, 0.0, -20, 90, 0),
    Odometry(1234.567, -0.001), BmsBasic(87, 95, 26.1, -12.4, 31.5), BmsExtended(1, 0x20, 0, 0x10),
]


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


def _fields(msg) -> dict:
    values = dataclasses.asdict(msg)
    values.pop("motor", None)  # carried by the id, not by a signal
    return {k: int(v) if isinstance(v, bool) else v for k, v in values.items()}


def test_dbc_describes_every_frame_the_codec_knows(db):
    assert sorted(m.frame_id for m in db.messages) == codec.known_ids()
    for message in db.messages:
        assert not message.is_extended_frame


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: type(m).__name__)
def test_cantools_decodes_codec_frames_to_the_same_values(db, msg):
    frame = codec.encode(msg)
    theirs = db.decode_message(frame.arbitration_id, frame.data, decode_choices=False)
    ours = _fields(codec.decode(*frame))
    assert set(theirs) == set(ours)
    for name, value in ours.items():
        assert theirs[name] == pytest.approx(value, abs=1e-9), name


@settings(max_examples=300, deadline=None)
@given(ident=st.sampled_from(_COMPARED_IDS), data=st.binary(min_size=8, max_size=8))
def test_cantools_and_codec_agree_on_any_payload(db, ident, data):
    theirs = db.decode_message(ident, data, decode_choices=False)
    ours = _fields(codec.decode(ident, data))
    for name, value in ours.items():
        if name == "enable":
            value = data[0]  # the codec reads any non-zero b0 as True
        assert theirs[name] == pytest.approx(value, abs=1e-9), (hex(ident), name)


def test_cantools_encodes_rounded_values_but_the_codec_truncates_like_the_sdk(db):
    # Why the codec does not encode with cantools: cantools rounds, the SDK truncates.
    values = {"linear": 0.251, "angular": -0.502, "lateral": 0.3, "steering": -1.2}
    theirs = db.encode_message(0x111, values)
    ours = codec.encode(MotionCommand(**values)).data
    assert theirs.hex().upper() == "00FBFE0A012CFB50"  # 251, -502, 300, -1200
    assert ours.hex().upper() == "00FAFE0B012CFB50"  # 250, -501, 300, -1200 (SDK bytes)
    exact = {"linear": 0.5, "angular": -0.3, "lateral": 0.0, "steering": 1.5}
    assert db.encode_message(0x111, exact) == codec.encode(MotionCommand(**exact)).data
