"""``python -m ommp_ros1 can encode|decode``: the printed text."""
from __future__ import annotations

import io
import re
import json

import pytest

from ommp_ros1.cli import main


def _run(capsys, *argv):
    status = main(["can", *argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("argv, line", [
    (["motion_command", "linear=0.5", "angular=0.251"], "111#01F400FA00000000"),
    (["motion_command", "linear=-0.502", "angular=0", "lateral=1.004", "steering=-2.001"],
     "111#FE0B000003EBF830"),
    (["motion_command", "linear=99", "angular=-99"], "111#7FFF800000000000"),
    (["control_mode", "mode=1"], "421#0100000000000000"),
    (["control_mode", "mode=0"], "421#0000000000000000"),
    (["light_command", "enable=1", "front_mode=3", "front_custom=50", "rear_mode=1",
      "rear_custom=0"], "121#0103320100000000"),
    (["light_command", "enable=0", "front_mode=3", "front_custom=50", "rear_mode=1",
      "rear_custom=9"], "121#0000000000000000"),
    (["brake", "mode=1"], "131#0100000000000000"),
    (["fault_clear", "code=0x02"], "441#0200000000000000"),
])
def test_encode_prints_cansend_form(capsys, argv, line):
    status, out, err = _run(capsys, "encode", *argv)
    assert (status, out, err) == (0, line + "\n", "")


@pytest.mark.parametrize("argv, pattern", [
    (["motion_command", "linear=0.5"], "missing angular="),
    (["motion_command", "linear=fast", "angular=0"], "linear='fast' is not a valid value"),
    (["motion_command", "linear=1", "angular=0", "speed=2"], "bad argument 'speed=2'; keys: linear"),
    (["motion_command", "linear=1", "linear=2", "angular=0"], "key linear given twice"),
    (["control_mode", "mode=300"], r"field mode: 300 is not an integer in \[0, 255\]"),
    (["light_command", "enable=maybe", "front_mode=0", "front_custom=0", "rear_mode=0",
      "rear_custom=0"], "enable='maybe'"),
    (["motion_command", "linear=nan", "angular=0"], "NaN"),
])
def test_encode_errors_name_the_culprit(capsys, argv, pattern):
    status, out, err = _run(capsys, "encode", *argv)
    assert status == 2 and out == ""
    assert err.startswith("error: ")
    assert re.search(pattern, err), err


def test_encode_rejects_an_unknown_name(capsys):
    with pytest.raises(SystemExit):
        main(["can", "encode", "warp_drive", "x=1"])
    assert "invalid choice: 'warp_drive'" in capsys.readouterr().err


CAPTURE = """\
(1700000000.123456) can0 221#01F4012C00000000
can0 211#000100FD01040007
253#FB50FFE7FFFE1DC0
(1700000000.2) vcan1 263#00F10023FB400000

this is not a frame
311#000004D2FFFFE9D2
221#01F4
7FF#DEADBEEF
121#0103320100000009
111#01F400FA00000000
421#01
441#00
361#50630100FFE00113
362#0102030400000000
231#0102640300000011
211#00010
"""

EXPECTED = [
    {"id": 545, "message": "motion_state", "linear": 0.5, "angular": 0.3, "lateral": 0.0,
     "steering": 0.0},
    {"id": 529, "message": "system_state", "vehicle_state": 0, "control_mode": 1,
     "battery_voltage": 25.3, "error_code": 260},
    {"id": 595, "message": "motor_hs", "motor": 3, "rpm": -1200, "current": -2.5,
     "pulses": -123456},
    {"id": 611, "message": "motor_ls", "motor": 3, "driver_voltage": 24.1,
     "driver_temperature": 35, "motor_temperature": -5, "driver_status": 64},
    {"id": 785, "message": "odometry", "left": 1.234, "right": -5.678},
    {"id": 2047, "message": "unknown", "data": "DEADBEEF"},
    {"id": 289, "message": "light_command", "enable": True, "front_mode": 3, "front_custom": 50,
     "rear_mode": 1, "rear_custom": 0},
    {"id": 273, "message": "motion_command", "linear": 0.5, "angular": 0.25, "lateral": 0.0,
     "steering": 0.0},
    {"id": 1057, "message": "control_mode", "mode": 1},
    {"id": 1089, "message": "fault_clear", "code": 0},
    {"id": 865, "message": "bms_basic", "soc": 80, "soh": 99, "voltage": 25.6, "current": -3.2,
     "temperature": 27.5},
    {"id": 866, "message": "bms_extended", "alarm1": 1, "alarm2": 2, "warn1": 3, "warn2": 4},
    {"id": 561, "message": "light_state", "enable": True, "front_mode": 2, "front_custom": 100,
     "rear_mode": 3, "rear_custom": 0},
]


def _decode(capsys, monkeypatch, text, *extra):
    monkeypatch.setattr("sys.stdin", io.StringIO(text))
    status, out, err = _run(capsys, "decode", *extra)
    return status, [json.loads(line) for line in out.splitlines()], err.splitlines()


def test_decode_prints_one_json_object_per_frame_and_reports_bad_lines(capsys, monkeypatch):
    status, objects, errors = _decode(capsys, monkeypatch, CAPTURE)
    assert objects == EXPECTED
    assert status == 1
    assert len(errors) == 3
    assert errors[0].startswith("line 6: not a candump line")
    assert errors[1].startswith("line 8: frame 0x221: 2 data bytes, motion_state needs 8")
    assert errors[2].startswith("line 17: odd number of hex digits")


def test_decode_of_a_clean_capture_exits_zero(capsys, monkeypatch):
    status, objects, errors = _decode(capsys, monkeypatch, "can0 221#0000000000000000\n")
    assert (status, errors) == (0, [])
    assert objects[0]["message"] == "motion_state"


def test_decode_with_stamps_adds_time_and_interface(capsys, monkeypatch):
    text = "(1700000000.123456) can0 421#01\n421#00\n"
    _, objects, _ = _decode(capsys, monkeypatch, text, "--stamps")
    assert objects == [
        {"id": 1057, "message": "control_mode", "mode": 1, "timestamp": 1700000000.123456,
         "interface": "can0"},
        {"id": 1057, "message": "control_mode", "mode": 0},
    ]


def test_decode_accepts_candumps_default_spaced_form(capsys, monkeypatch):
    text = ("  can0  221   [8]  01 F4 01 2C 00 00 00 00\n"
            "(1700000000.5) can1 421 [1] 01\n"
            "  can0  221   [3]  01 F4\n")
    status, objects, errors = _decode(capsys, monkeypatch, text)
    assert objects == [EXPECTED[0], {"id": 1057, "message": "control_mode", "mode": 1}]
    assert status == 1 and len(errors) == 1
    assert errors[0].startswith("line 3: [3] does not match 2 data bytes")


def test_decode_reads_a_file(capsys, tmp_path):
    path = tmp_path / "capture.log"
    path.write_text(CAPTURE)
    status, out, _ = _run(capsys, "decode", str(path))
    assert status == 1
    assert [json.loads(line) for line in out.splitlines()] == EXPECTED


def test_decode_of_a_missing_file_names_it(capsys, tmp_path):
    missing = tmp_path / "nope.log"
    status, out, err = _run(capsys, "decode", str(missing))
    assert status == 2 and out == ""
    assert f"cannot read {missing}" in err


def test_encode_then_decode_round_trip(capsys, monkeypatch):
    _, line, _ = _run(capsys, "encode", "motion_command", "linear=-1.2", "angular=0.3")
    _, objects, _ = _decode(capsys, monkeypatch, line)
    assert objects == [{"id": 273, "message": "motion_command", "linear": -1.2, "angular": 0.3,
                        "lateral": 0.0, "steering": 0.0}]
