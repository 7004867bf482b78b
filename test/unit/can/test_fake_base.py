"""FakeBase alone on the virtual bus, driven frame by frame from a test bus."""
from __future__ import annotations

import math
import time
from collections import Counter

import can
import pytest

from canhelpers import collect, drain, make_bus, no_leaks, virtual_channel, wait_for  # noqa: F401
from ommp_ros1.can import codec, frames as fr
from ommp_ros1.can.config import BASE_MODELS, FakeBaseConfig
from ommp_ros1.config import from_dict
from ommp_ros1.errors import ConfigError
from ommp_ros1.can.fake_base import FakeBase


def send(bus, msg):
    frame = codec.encode(msg)
    bus.send(can.Message(arbitration_id=frame.arbitration_id, data=frame.data, is_extended_id=False))


def command(bus, linear, angular, seconds, rate_hz=50.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        send(bus, fr.MotionCommand(linear, angular))
        time.sleep(1.0 / rate_hz)


def decoded(messages, cls):
    out = []
    for m in messages:
        try:
            msg = codec.decode(m.arbitration_id, bytes(m.data))
        except codec.CodecError:
            continue
        if isinstance(msg, cls):
            out.append(msg)
    return out


@pytest.fixture
def host(make_bus):
    return make_bus()


@pytest.fixture
def base(make_bus):
    with FakeBase(make_bus(), FakeBaseConfig()) as fake:
        yield fake


def test_boots_in_standby_and_ignores_motion_commands(base, host):
    command(host, 0.5, 0.0, 0.2)
    state = base.state()
    assert state.control_mode == fr.MODE_STANDBY and state.actual == (0.0, 0.0)
    assert decoded(collect(host, 0.15), fr.SystemState)[-1].control_mode == fr.MODE_STANDBY


def test_obeys_commands_within_its_acceleration_limit(base, host):
    send(host, fr.ControlModeCommand(fr.MODE_CAN))
    wait_for(lambda: base.state().control_mode == fr.MODE_CAN)
    start = time.monotonic()
    command(host, 1.0, 0.0, 0.2)
    # one sim tick of slack: a command arriving mid-tick acts over the whole tick
    elapsed = time.monotonic() - start + 1.0 / FakeBaseConfig().sim_rate_hz
    limit = BASE_MODELS["scout_mini"].max_linear_accel_mps2 * elapsed
    assert 0.0 < base.state().actual[0] <= limit + 1e-9
    command(host, 1.0, 0.0, 0.6)
    assert base.state().actual[0] == pytest.approx(1.0)
    assert base.true_pose().x > 0.3 and abs(base.true_pose().y) < 1e-9


def test_stops_by_itself_half_a_second_after_the_last_command(base, host):
    send(host, fr.ControlModeCommand(fr.MODE_CAN))
    command(host, 0.3, 0.0, 0.4)
    time.sleep(0.4)
    assert base.state().target == (0.3, 0.0)  # still inside the 500 ms
    time.sleep(0.25)
    assert base.state().target == (0.0, 0.0)


def test_feedback_rates_follow_the_protocol_note(base, host):
    drain(host)
    counts = Counter(m.arbitration_id for m in collect(host, 1.0))
    fast = [counts[i] for i in (fr.MOTION_STATE_ID, fr.ODOMETRY_ID, 0x251, 0x252, 0x253, 0x254)]
    slow = [counts[i] for i in (fr.SYSTEM_STATE_ID, 0x261, 0x262, 0x263, 0x264)]
    # every 20 ms and every 100 ms (Scout): never faster, in a 5:1 ratio, each group together
    # (how close to nominal a loaded machine gets is not asserted)
    assert max(fast) - min(fast) <= 1 and max(slow) - min(slow) <= 1
    assert 0 < max(fast) <= 51 and 0 < max(slow) <= 11
    assert 4.0 <= min(fast) / max(slow) <= 6.0
    assert counts[0x255] == 0 and counts[0x265] == 0


def test_motor_rpm_and_odometer_match_the_wheel_speeds(base, host):
    send(host, fr.ControlModeCommand(fr.MODE_CAN))
    command(host, 0.4, 0.5, 0.8)
    model = BASE_MODELS["scout_mini"]
    right, left = 0.4 + 0.5 * model.track_m / 2, 0.4 - 0.5 * model.track_m / 2
    rpm = {m.motor: m.rpm for m in decoded(collect(host, 0.05), fr.MotorHighSpeed)}
    per_mps = 60 * model.gear_ratio / (2 * math.pi * model.wheel_radius_m)
    assert rpm[1] == rpm[3] == round(right * per_mps) and rpm[2] == rpm[4] == round(left * per_mps)
    odo = decoded(collect(host, 0.05), fr.Odometry)[-1]
    assert (odo.right - odo.left) / model.track_m == pytest.approx(base.true_pose().yaw, abs=0.01)


def test_total_frame_loss_silences_it(make_bus, host):
    with FakeBase(make_bus(), FakeBaseConfig(loss_probability=1.0)) as base:
        send(host, fr.ControlModeCommand(fr.MODE_CAN))
        assert collect(host, 0.2) == []
        assert base.state().control_mode == fr.MODE_STANDBY  # the 0x421 was lost too


def test_latency_delays_the_first_frame(make_bus, host):
    start = time.monotonic()
    with FakeBase(make_bus(), FakeBaseConfig(latency_s=0.15)):
        first = host.recv(1.0)
        assert first is not None and time.monotonic() - start >= 0.15


def test_estop_stops_at_once_and_blocks_enabling(base, host):
    send(host, fr.ControlModeCommand(fr.MODE_CAN))
    command(host, 0.5, 0.0, 0.4)
    base.estop(True)
    send(host, fr.ControlModeCommand(fr.MODE_CAN))
    time.sleep(0.05)
    state = base.state()
    assert state.vehicle_state == fr.VEHICLE_ESTOP and state.actual == (0.0, 0.0)
    assert state.control_mode == fr.MODE_STANDBY
    drain(host)
    assert decoded(collect(host, 0.15), fr.SystemState)[-1].vehicle_state == fr.VEHICLE_ESTOP


def test_error_code_is_reported_and_cleared_by_0x441(base, host):
    base.set_error(0x0002)
    drain(host)
    assert decoded(collect(host, 0.15), fr.SystemState)[-1].error_code == 0x0002
    send(host, fr.FaultClear(fr.FAULT_CLEAR_ALL))
    wait_for(lambda: base.state().error_code == 0)
    with pytest.raises(ValueError, match="0x10000|65536"):
        base.set_error(0x10000)


def test_reboot_is_silent_then_standby_with_zeroed_counters(base, host):
    send(host, fr.ControlModeCommand(fr.MODE_CAN))
    command(host, 0.5, 0.0, 0.5)
    base.reboot()
    time.sleep(0.02)
    drain(host)
    assert collect(host, 0.3) == []
    wait_for(lambda: not base.state().rebooting, timeout=1.0)
    odo = decoded(collect(host, 0.1), fr.Odometry)
    assert base.state().control_mode == fr.MODE_STANDBY and odo[-1] == fr.Odometry(0.0, 0.0)


@pytest.mark.parametrize("data, match", [
    ({"loss_probability": 1.5}, "loss_probability"),
    ({"sim_rate_hz": 100.0}, "sim_rate_hz"),
    ({"model": "hunter"}, "unknown base model 'hunter'"),
    ({"latencyy_s": 0.1}, "unknown key"),
])
def test_bad_config_is_rejected_by_name(data, match):
    with pytest.raises(ConfigError, match=match):
        from_dict(FakeBaseConfig, data, "fake_base")


def test_runtime_injection_rejects_bad_values(base):
    with pytest.raises(ValueError, match="loss probability"):
        base.set_loss(-0.1)
    with pytest.raises(ValueError, match="latency"):
        base.set_latency(float("nan"))
