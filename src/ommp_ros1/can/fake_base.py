"""A simulated AgileX base on a python-can bus, answering like the real one (ROS-free).

``FakeBase(bus, config)`` boots in standby (0x211 b1 = 0) and ignores 0x111
until a 0x421 b0 = 1 arrives; in CAN mode it tracks the commanded linear speed
and yaw rate within the model's limits and accelerations, integrates the
unicycle kinematics at ``sim_rate_hz``, and stops by itself when no 0x111 came
for ``command_timeout_s`` (the vendor's 500 ms communication protection).

It sends, at the periods of ``shared/agilex_protocol.md`` section 3.2 (taken from
the :class:`~ommp_ros1.can.config.BaseModel`): 0x221 motion state, 0x251.. motor
rpm (wheel rpm times the gear ratio; motor 1 front-right, 2 front-left, 3
rear-right, 4 rear-left, each reporting its wheel's forward speed), 0x311
cumulative wheel distances, 0x211 system state and 0x261.. driver state.

Fault injection: ``loss_probability`` and ``latency_s`` of the config (and
:meth:`set_loss` / :meth:`set_latency`), :meth:`estop` (vehicle state 1, instant
stop, back to standby), :meth:`set_error` (0x211 error bits, cleared by 0x441),
and :meth:`reboot` (silent for ``reboot_s``, then standby with zeroed counters).
:meth:`true_pose` is the simulated ground truth.
"""
from __future__ import annotations

import collections
import logging
import math
import random
import threading
import time
from dataclasses import dataclass
from typing import Deque, List, Tuple

import can

from . import codec
from . import frames as fr
from .config import FakeBaseConfig
from ..geometry import Pose2D
from .odometry import Odometry

_LOG = logging.getLogger(__name__)
_RECV_TIMEOUT_S = 0.05


@dataclass(frozen=True)
class FakeBaseState:
    """What the fake base is doing: control mode, vehicle state, error bits,
    commanded and actual (linear [m/s], angular [rad/s]), whether it reboots, the
    0x111 it obeyed and every frame it decoded (lost or not)."""

    control_mode: int
    vehicle_state: int
    error_code: int
    target: Tuple[float, float]
    actual: Tuple[float, float]
    rebooting: bool
    commands_received: int
    frames_received: int


def _approach(value: float, target: float, step: float) -> float:
    """Move ``value`` toward ``target`` by at most ``step``."""
    return target if abs(target - value) <= step else value + math.copysign(step, target - value)


class FakeBase:
    """See the module docstring. Use as a context manager or :meth:`start` / :meth:`close`.

    Args:
        bus: an open python-can bus; the caller owns and closes it.
        config: model, rates and injected faults.
    """

    def __init__(self, bus: can.BusABC, config: FakeBaseConfig = FakeBaseConfig()) -> None:
        self._bus = bus
        self._cfg = config
        self._base = config.base()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._rng = random.Random(config.seed)
        self._loss = config.loss_probability
        self._latency = config.latency_s
        self._outbox: Deque[Tuple[float, can.Message]] = collections.deque()
        self._threads: Tuple[threading.Thread, ...] = ()
        self._truth = Odometry(self._base.track_m)
        self._truth.reset(Pose2D(config.x_m, config.y_m, config.yaw_rad))
        self._vehicle_state = config.vehicle_state
        self._error_code = config.error_code
        self._commands = 0
        self._frames = 0
        self._reboot_until = -math.inf
        self._power_on(time.perf_counter())

    def _power_on(self, now: float) -> None:
        """State after power-on or reboot: standby, still, counters at zero."""
        self._mode = self._cfg.boot_mode
        self._target = (0.0, 0.0)
        self._actual = (0.0, 0.0)
        self._last_cmd = -math.inf
        self._wheels = [0.0, 0.0]  # cumulative left, right [m]
        self._pulses = [0.0] * self._base.motors
        self._count = 0
        self._next_fast = self._next_system = self._next_ls = now

    # --- life cycle ------------------------------------------------------------
    def start(self) -> "FakeBase":
        """Start the receive and simulation threads (idempotent)."""
        if not self._threads:
            name = getattr(self._bus, "channel_info", "bus")
            self._threads = (threading.Thread(target=self._rx_loop, name=f"fake-rx {name}", daemon=True),
                             threading.Thread(target=self._sim_loop, name=f"fake-sim {name}", daemon=True))
            for thread in self._threads:
                thread.start()
        return self

    def close(self) -> None:
        """Stop and join the threads (the bus stays open)."""
        self._stop.set()
        for thread in self._threads:
            thread.join()

    def __enter__(self) -> "FakeBase":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    # --- fault injection and ground truth -----------------------------------------
    def estop(self, active: bool = True) -> None:
        """Press (True) or release the e-stop. Pressing stops at once and drops to standby."""
        with self._lock:
            if active:
                self._vehicle_state = fr.VEHICLE_ESTOP
                self._mode = fr.MODE_STANDBY
                self._target = self._actual = (0.0, 0.0)
            else:
                self._vehicle_state = fr.VEHICLE_NORMAL

    def set_error(self, code: int) -> None:
        """Set the 0x211 error bits (``(b4 << 8) | b5``)."""
        if not 0 <= code <= 0xFFFF:
            raise ValueError(f"error code {code!r} not in 0..0xFFFF")
        with self._lock:
            self._error_code = code

    def reboot(self) -> None:
        """Go silent for ``reboot_s``, then come back in standby with zeroed counters."""
        with self._lock:
            self._reboot_until = time.perf_counter() + self._cfg.reboot_s
            self._outbox.clear()
            self._target = self._actual = (0.0, 0.0)

    def set_loss(self, probability: float) -> None:
        """Lose each frame (in and out) with ``probability``."""
        if not 0.0 <= probability <= 1.0:
            raise ValueError(f"loss probability {probability!r} not in [0, 1]")
        with self._lock:
            self._loss = probability

    def set_latency(self, seconds: float) -> None:
        """Delay every outgoing frame by ``seconds`` (rounded up to a sim tick)."""
        if not (math.isfinite(seconds) and seconds >= 0):
            raise ValueError(f"latency {seconds!r} must be >= 0")
        with self._lock:
            self._latency = seconds

    def true_pose(self) -> Pose2D:
        """The simulated pose (ground truth) in the frame of the initial pose."""
        with self._lock:
            return self._truth.pose

    def state(self) -> FakeBaseState:
        """A snapshot of the simulated base."""
        with self._lock:
            return FakeBaseState(self._mode, self._vehicle_state, self._error_code, self._target,
                                 self._actual, time.perf_counter() < self._reboot_until, self._commands,
                                 self._frames)

    # --- receive -----------------------------------------------------------------
    def _rx_loop(self) -> None:
        while not self._stop.is_set():
            try:
                message = self._bus.recv(_RECV_TIMEOUT_S)
            except (can.CanError, OSError, ValueError) as err:
                _LOG.debug("fake base receive failed: %s", err)
                time.sleep(_RECV_TIMEOUT_S)
                continue
            if message is None or message.is_error_frame or message.is_extended_id:
                continue
            try:
                msg = codec.decode(message.arbitration_id, bytes(message.data))
            except codec.CodecError:
                continue  # the real base ignores what it does not know
            with self._lock:
                self._frames += 1
                if self._rng.random() >= self._loss and time.perf_counter() >= self._reboot_until:
                    self._obey(msg, time.perf_counter())

    def _obey(self, msg, now: float) -> None:
        if isinstance(msg, fr.ControlModeCommand):
            if self._vehicle_state == fr.VEHICLE_NORMAL:
                self._mode = msg.mode
        elif isinstance(msg, fr.MotionCommand):
            if self._mode == fr.MODE_CAN and self._vehicle_state == fr.VEHICLE_NORMAL:
                base = self._base
                self._target = (min(max(msg.linear, -base.max_linear_mps), base.max_linear_mps),
                                min(max(msg.angular, -base.max_angular_radps), base.max_angular_radps))
                self._last_cmd = now
                self._commands += 1
        elif isinstance(msg, fr.FaultClear):
            self._error_code = 0 if msg.code == fr.FAULT_CLEAR_ALL else self._error_code

    # --- simulate and send --------------------------------------------------------
    def _sim_loop(self) -> None:
        period = 1.0 / self._cfg.sim_rate_hz
        last = next_tick = time.perf_counter()
        while not self._stop.is_set():
            next_tick += period
            delay = next_tick - time.perf_counter()
            if delay > 0:
                self._stop.wait(delay)
            now = time.perf_counter()
            if next_tick < now - period:  # fell behind: resume without bursting
                next_tick = now
            with self._lock:
                self._step(now, now - last)
                due = self._due(now)
            last = now
            for message in due:
                self._transmit(message)

    def _step(self, now: float, dt: float) -> None:
        if now < self._reboot_until:
            return
        if self._reboot_until > -math.inf:  # reboot just ended
            self._reboot_until = -math.inf
            self._power_on(now)
            _LOG.info("fake base rebooted into mode %d", self._mode)
        if now - self._last_cmd > self._cfg.command_timeout_s or self._mode != fr.MODE_CAN:
            self._target = (0.0, 0.0)
        base = self._base
        linear = _approach(self._actual[0], self._target[0], base.max_linear_accel_mps2 * dt)
        angular = _approach(self._actual[1], self._target[1], base.max_angular_accel_radps2 * dt)
        # average of old and new speeds: exact for the piecewise-linear ramp
        distance = 0.5 * (linear + self._actual[0]) * dt
        dyaw = 0.5 * (angular + self._actual[1]) * dt
        self._actual = (linear, angular)
        self._truth.add_arc(distance, dyaw)
        half = 0.5 * base.track_m * dyaw
        self._wheels[0] += distance - half
        self._wheels[1] += distance + half
        right, left = self._wheel_speeds()
        revs_per_m = base.gear_ratio / (2.0 * math.pi * base.wheel_radius_m)
        for index in range(base.motors):
            speed = right if index % 2 == 0 else left
            self._pulses[index] += speed * dt * revs_per_m * self._cfg.pulses_per_rev

    def _wheel_speeds(self) -> Tuple[float, float]:
        """(right, left) wheel speeds [m/s] of the actual twist."""
        half = 0.5 * self._base.track_m * self._actual[1]
        return self._actual[0] + half, self._actual[0] - half

    def _due(self, now: float) -> List[can.Message]:
        """Queue the frames whose period elapsed; return those whose latency passed."""
        if now < self._reboot_until:
            return []
        base, out = self._base, []
        if now >= self._next_fast:
            self._next_fast = max(self._next_fast + base.fast_period_s, now)
            out.extend(self._fast_frames())
        if now >= self._next_system:
            self._next_system = max(self._next_system + base.system_state_period_s, now)
            out.append(fr.SystemState(self._vehicle_state, self._mode, base.battery_voltage_v,
                                      self._error_code, self._count))
            self._count = (self._count + 1) % 256
        if now >= self._next_ls:
            self._next_ls = max(self._next_ls + base.motor_ls_period_s, now)
            out.extend(fr.MotorLowSpeed(n, base.battery_voltage_v, 30, 28, 0)
                       for n in range(1, base.motors + 1))
        for msg in out:
            if self._rng.random() >= self._loss:
                frame = codec.encode(msg)
                self._outbox.append((now + self._latency, can.Message(
                    arbitration_id=frame.arbitration_id, data=frame.data, is_extended_id=False)))
        ready = []
        while self._outbox and self._outbox[0][0] <= now:
            ready.append(self._outbox.popleft()[1])
        return ready

    def _fast_frames(self) -> list:
        base = self._base
        right, left = self._wheel_speeds()
        rpm_per_mps = 60.0 * base.gear_ratio / (2.0 * math.pi * base.wheel_radius_m)
        frames: list = [fr.MotionState(self._actual[0], self._actual[1])]
        for index in range(base.motors):
            speed = right if index % 2 == 0 else left
            frames.append(fr.MotorHighSpeed(index + 1, int(round(speed * rpm_per_mps)), 0.3,
                                            int(self._pulses[index])))
        frames.append(fr.Odometry(self._wheels[0], self._wheels[1]))
        return frames

    def _transmit(self, message: can.Message) -> None:
        try:
            self._bus.send(message)
        except (can.CanError, OSError) as err:
            _LOG.debug("fake base send failed: %s", err)
