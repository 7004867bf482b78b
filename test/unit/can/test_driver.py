"""BaseDriver paired with FakeBase on python-can's virtual bus (one process)."""
from __future__ import annotations

import math
import time

import can
import pytest
from hypothesis import given, strategies as st

from canhelpers import collect, drain, make_bus, no_leaks, virtual_channel, wait_for  # noqa: F401 (fixtures)
from ommp_ros1.can import codec, frames as fr
from ommp_ros1.can.config import DriverConfig, FakeBaseConfig
from ommp_ros1.can.driver import BaseDriver, DriverState, limit_twist, wheel_to_twist
from ommp_ros1.can.fake_base import FakeBase

TRACK = DriverConfig().base().track_m


def motion_frames(messages):
    return [codec.decode(m.arbitration_id, bytes(m.data)) for m in messages
            if m.arbitration_id == fr.MOTION_COMMAND_ID]


def send_raw(bus, ident, data, **kw):
    bus.send(can.Message(arbitration_id=ident, data=data, is_extended_id=kw.pop("is_extended_id", False), **kw))


@pytest.fixture
def pair(make_bus):
    """A running driver and fake base, plus a sniffer bus on the same channel."""
    sniffer = make_bus()
    with FakeBase(make_bus(), FakeBaseConfig()) as base, BaseDriver(make_bus(), DriverConfig()) as driver:
        wait_for(lambda: driver.state is DriverState.RUNNING, what="CAN mode confirmed")
        yield driver, base, sniffer


def drive(driver, v_right, v_left, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        driver.set_wheel_command(v_right, v_left)
        time.sleep(0.01)


@given(st.floats(-10, 10), st.floats(-10, 10))
def test_limited_twist_is_within_limits_and_keeps_curvature(v_right, v_left):
    linear, angular = wheel_to_twist(v_right, v_left, TRACK)
    lim_l, lim_a = limit_twist(linear, angular, 1.5, 0.5)
    assert abs(lim_l) <= 1.5 + 1e-12 and abs(lim_a) <= 0.5 + 1e-12
    assert lim_l * angular == pytest.approx(lim_a * linear, abs=1e-9)  # same curvature
    if abs(linear) <= 1.5 and abs(angular) <= 0.5:
        assert (lim_l, lim_a) == (linear, angular)


def test_wheel_to_twist_uses_the_axle_track():
    assert wheel_to_twist(0.6, 0.4, 0.5) == pytest.approx((0.5, 0.4))


def test_driver_enables_a_base_that_boots_in_standby(pair):
    driver, base, _ = pair
    assert base.state().control_mode == fr.MODE_CAN
    assert driver.status().counts["enable_requests"] >= 1


def test_wheel_command_moves_the_base_and_odometry_follows(pair):
    driver, base, _ = pair
    drive(driver, 0.55, 0.45, 1.2)  # 0.5 m/s, 0.222 rad/s
    state = base.state()
    assert state.actual[0] == pytest.approx(0.5, abs=1e-3)
    assert state.actual[1] == pytest.approx(0.1 / TRACK, abs=1e-3)
    odom, truth = driver.odometry(), base.true_pose()
    assert odom.linear == pytest.approx(0.5, abs=1e-3)
    assert math.hypot(odom.pose.x - truth.x, odom.pose.y - truth.y) < 0.03
    assert odom.pose.yaw == pytest.approx(truth.yaw, abs=0.02)


def test_commands_beyond_the_model_limits_are_scaled_down(pair):
    driver, base, sniffer = pair
    limits = DriverConfig().base()
    linear, angular = driver.set_wheel_command(10.0, -10.0)  # spin far beyond the limit
    assert abs(angular) == pytest.approx(limits.max_angular_radps) and linear == 0.0
    drain(sniffer)
    sent = motion_frames(collect(sniffer, 0.05))
    assert sent and all(abs(m.angular) <= limits.max_angular_radps for m in sent)


def test_command_timeout_sends_zero_speed_and_the_base_stops(pair):
    driver, base, sniffer = pair
    drive(driver, 0.3, 0.3, 0.3)
    driver.set_wheel_command(0.3, 0.3)
    assert driver.status().cmd_timed_out is False
    time.sleep(0.12)  # > cmd_timeout 0.1 s
    assert driver.status().cmd_timed_out
    drain(sniffer)
    sent = motion_frames(collect(sniffer, 0.1))
    assert len(sent) >= 15 and all(m.linear == 0.0 and m.angular == 0.0 for m in sent)
    wait_for(lambda: base.state().actual == (0.0, 0.0), what="base standing still")


def test_non_finite_command_is_rejected_and_counted(pair):
    driver, base, _ = pair
    driver.set_wheel_command(0.2, 0.2)
    with pytest.raises(ValueError, match="not finite"):
        driver.set_wheel_command(float("nan"), 0.2)
    with pytest.raises(ValueError, match="v_left=inf"):
        driver.set_wheel_command(0.2, float("inf"))
    assert driver.status().counts["rejected_commands"] == 2


def test_lost_feedback_is_a_fault_and_a_rebooted_base_is_re_enabled(pair):
    driver, base, sniffer = pair
    drive(driver, 0.3, 0.3, 0.2)
    base.reboot()  # silent for 0.5 s, then standby
    wait_for(lambda: driver.state is DriverState.FAULT, timeout=0.5, what="feedback fault")
    assert driver.status().counts["feedback_faults"] == 1
    drain(sniffer)
    sent = motion_frames(collect(sniffer, 0.05))
    assert sent and all(m.linear == 0.0 for m in sent)  # commands still arrive, speed is zero
    wait_for(lambda: not base.state().rebooting, timeout=1.0, what="base back (in standby)")
    drive(driver, 0.3, 0.3, 0.4)
    assert driver.state is DriverState.RUNNING
    assert base.state().control_mode == fr.MODE_CAN and base.state().actual[0] > 0.1


def test_estop_shows_in_status_and_is_re_enabled_after_release(pair):
    driver, base, _ = pair
    base.estop(True)
    wait_for(lambda: driver.status().vehicle_state == fr.VEHICLE_ESTOP, what="e-stop in status")
    assert driver.state is DriverState.ENABLING  # the base dropped to standby
    base.estop(False)
    wait_for(lambda: driver.state is DriverState.RUNNING, what="re-enabled after e-stop")


def test_error_bits_are_reported_as_words(pair):
    driver, base, _ = pair
    base.set_error(0x0004 | 0x0100)
    wait_for(lambda: driver.status().error_code == 0x0104, what="error code")
    assert driver.status().error_words == ("rc signal lost", "motor driver error")


def test_garbage_frames_are_counted_and_ignored(pair):
    driver, base, sniffer = pair
    send_raw(sniffer, 0x7FF, b"\x00" * 8)                      # unknown id
    send_raw(sniffer, fr.MOTION_STATE_ID, b"\x01\x02")          # short 0x221
    send_raw(sniffer, 0x221, b"\x00" * 8, is_extended_id=True)  # extended id
    send_raw(sniffer, 0x0, b"", is_error_frame=True)
    wait_for(lambda: driver.status().counts.get("short", 0) == 1, what="short frame counted")
    counts = driver.status().counts
    assert counts["unknown"] == 2 and counts["error_frames"] == 1
    drive(driver, 0.2, 0.2, 0.2)
    assert driver.state is DriverState.RUNNING and base.state().target[0] == pytest.approx(0.2)


def test_status_reports_battery_rates_and_motors(pair):
    driver, _, _ = pair
    time.sleep(1.1)  # one full rate window
    status = driver.status()
    assert status.battery_voltage == pytest.approx(26.0)
    assert status.control_mode == fr.MODE_CAN and status.state == "running"
    # present and never above nominal (how close to nominal is the benchmark's business)
    assert 0 < status.rates_hz[fr.MOTION_COMMAND_ID] < 210
    assert 0 < status.rates_hz[fr.MOTION_STATE_ID] < 55
    assert sorted(status.motors) == [1, 2, 3, 4]


def test_shutdown_sends_zero_speed_then_standby(make_bus):
    sniffer = make_bus()
    with FakeBase(make_bus(), FakeBaseConfig()) as base:
        driver = BaseDriver(make_bus(), DriverConfig()).start()
        wait_for(lambda: driver.state is DriverState.RUNNING)
        drive(driver, 0.3, 0.3, 0.1)
        drain(sniffer)
        driver.close()
        tail = [codec.decode(m.arbitration_id, bytes(m.data)) for m in collect(sniffer, 0.1)
                if m.arbitration_id in (fr.MOTION_COMMAND_ID, fr.CONTROL_MODE_ID)]
        assert tail[-1] == fr.ControlModeCommand(fr.MODE_STANDBY)
        assert tail[-4:-1] == [fr.MotionCommand(0.0, 0.0)] * 3
        wait_for(lambda: base.state().control_mode == fr.MODE_STANDBY)
        assert driver.state is DriverState.STOPPED
        driver.close()  # idempotent


def test_odometer_source_integrates_0x311(make_bus):
    with FakeBase(make_bus(), FakeBaseConfig()) as base, \
            BaseDriver(make_bus(), DriverConfig(odometry_source="odometer")) as driver:
        wait_for(lambda: driver.state is DriverState.RUNNING)
        drive(driver, 0.5, 0.4, 1.0)
        odom, truth = driver.odometry().pose, base.true_pose()
        assert math.hypot(odom.x - truth.x, odom.y - truth.y) < 0.02
        assert odom.yaw == pytest.approx(truth.yaw, abs=0.01)


def test_timing_samples_are_kept_for_the_benchmark(make_bus):
    with FakeBase(make_bus(), FakeBaseConfig()), \
            BaseDriver(make_bus(), DriverConfig(timing_samples=100)) as driver:
        wait_for(lambda: driver.state is DriverState.RUNNING)
        drive(driver, 0.1, 0.1, 0.6)
        assert 0 < len(driver.latencies_s) <= 100 and len(driver.periods_s) == 100
        assert all(0 <= x < 0.1 for x in driver.latencies_s)


def test_odometer_odometry_survives_a_base_reboot(make_bus):
    with FakeBase(make_bus(), FakeBaseConfig()) as base, \
            BaseDriver(make_bus(), DriverConfig(odometry_source="odometer")) as driver:
        wait_for(lambda: driver.state is DriverState.RUNNING)
        drive(driver, 0.3, 0.3, 0.6)
        before = driver.odometry().pose.x
        base.reboot()  # counters restart from zero after the silence
        wait_for(lambda: not base.state().rebooting, timeout=1.0)
        drive(driver, 0.3, 0.3, 0.5)
        odom, truth = driver.odometry().pose, base.true_pose()
        assert odom.x > before  # no jump back to the restarted counters
        assert odom.x == pytest.approx(truth.x, abs=0.03)


def test_realtime_priority_that_is_not_permitted_warns_and_runs(make_bus, monkeypatch, caplog):
    import os

    def refuse(*_args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    with FakeBase(make_bus(), FakeBaseConfig()), \
            BaseDriver(make_bus(), DriverConfig(tx_realtime_priority=20)) as driver:
        wait_for(lambda: driver.state is DriverState.RUNNING)
    assert "thread real-time priority 20" in caplog.text and "real-time priority 19" in caplog.text


def test_a_late_odometer_frame_counts_its_distance(make_bus):
    """0x311 half a second late at 2 m/s (a loaded machine): 1 m of counter is motion, not a reset."""
    with BaseDriver(make_bus(), DriverConfig(odometry_source="odometer")) as driver:
        for stamp, dist in ((100.0, 5.0), (100.02, 5.04), (100.52, 6.04), (100.54, 6.08)):
            driver._apply(fr.Odometry(left=dist, right=dist), time.perf_counter(), stamp)
        assert driver.odometry().pose.x == pytest.approx(1.08, abs=1e-9)
        driver._apply(fr.Odometry(left=0.0, right=0.0), time.perf_counter(), 100.56)  # counters restarted
        assert driver.odometry().pose.x == pytest.approx(1.08, abs=1e-9)


def test_an_odometer_step_counts_when_its_stamps_were_bunched(make_bus):
    """The broker stamps frames as it forwards them; starved, it stamped two 0x311 sent 0.6 s
    apart 10 ms apart. The 1.2 m between them arrived 0.6 s apart here: motion, not a reset."""
    with BaseDriver(make_bus(), DriverConfig(odometry_source="odometer")) as driver:
        t0 = time.perf_counter()
        driver._apply(fr.Odometry(left=5.0, right=5.0), t0, 100.0)
        driver._apply(fr.Odometry(left=6.2, right=6.2), t0 + 0.6, 100.01)
        assert driver.odometry().pose.x == pytest.approx(1.2, abs=1e-9)
        assert driver.status().counts["odometer_resets"] == 0


def test_a_gap_in_motion_feedback_is_bridged(make_bus):
    """0x221 0.8 s apart at 1.75 m/s (the sender starved): the base drove 1.4 m meanwhile."""
    with BaseDriver(make_bus(), DriverConfig()) as driver:
        for stamp in (100.0, 100.02, 100.82, 100.84):
            driver._apply(fr.MotionState(1.75, 0.0), time.perf_counter(), stamp)
        assert driver.odometry().pose.x == pytest.approx(1.75 * 0.84, abs=1e-9)
        driver._apply(fr.MotionState(1.75, 0.0), time.perf_counter(), 102.84)  # 2 s: only 1 s counts
        assert driver.odometry().pose.x == pytest.approx(1.75 * 1.84, abs=1e-9)


def test_a_feedback_fault_keeps_the_odometer_distance(make_bus):
    """Late feedback faults the driver; the distance driven meanwhile still counts when it resumes."""
    config = DriverConfig(odometry_source="odometer")
    with BaseDriver(make_bus(), config) as driver:
        driver._apply(fr.Odometry(left=5.0, right=5.0), time.perf_counter(), 100.0)
        driver._apply(fr.MotionState(1.0, 0.0), time.perf_counter(), 100.0)
        wait_for(lambda: driver.status().counts["feedback_faults"] >= 1, what="the feedback fault")
        driver._apply(fr.Odometry(left=5.5, right=5.5), time.perf_counter(), 100.5)
        assert driver.odometry().pose.x == pytest.approx(0.5, abs=1e-9)
