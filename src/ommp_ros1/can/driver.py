"""The host side of an AgileX base: wheel commands in, 0x111 at 200 Hz out (ROS-free).

``BaseDriver(bus, config)`` owns two threads on an injected python-can bus:

* **tx** streams 0x111 at ``command_rate_hz`` on absolute deadlines, each frame
  carrying the latest wheel command. With ``phase_lock`` the deadline grid
  drifts (at most ``phase_step_s`` per period) until ticks fall ``phase_lag_s``
  after command arrivals: a 200 Hz command stream (the paper's f_con) then
  reaches the bus within about the lag instead of up to one period, while the
  stream stays on a 200 Hz grid whatever the commands do.
  While the base is not in CAN mode it also sends 0x421 (CAN mode) every
  ``enable_period_s``: the current SDK sends it once, and a rebooted base then
  stays in standby (``shared/agilex_protocol.md`` section 4.7).
* **rx** decodes feedback: 0x211 (mode, battery, errors), 0x221 (twist, odometry),
  0x311, 0x25x, 0x26x, 0x361. Unknown ids, short frames and error frames are
  counted, never raised.

State machine (:class:`DriverState`): ``enabling`` until 0x211 b1 == 1, then
``running``; back to ``enabling`` whenever 0x211 reports another mode; ``fault``
when no 0x221 arrived for ``feedback_timeout_s`` (the mode is then unknown
until a fresh 0x211 confirms it); ``stopped`` after :meth:`close`. Outside
``running``, with an e-stopped base, or when no wheel command came for
``cmd_timeout_s``, the frames carry zero speed.

Threads never wait for each other on the 200 Hz path: the tx thread sleeps on
an Event, reads the latest command as one atomically replaced tuple, and takes
the state lock only for a state change; each thread owns its counters. (A lock
held by a preempted rx thread would otherwise delay the tick: priority inversion
on a busy machine.)

Odometry: by default from 0x221, like the vendor nodes. 0x311 would survive
lost frames (its distances are cumulative), but on these skid-steer bases the
yaw from ``(d_right - d_left) / track`` needs an effective track that slip makes
differ from the geometric one, while 0x221 carries the firmware's own yaw rate.
``odometry_source: odometer`` selects 0x311 for a calibrated track.
"""
from __future__ import annotations

import collections
import enum
import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Deque, Dict, Optional, Tuple

import can

from . import codec
from . import frames as fr
from .config import DriverConfig
from ..geometry import Pose2D
from .odometry import Odometry
from .realtime import make_realtime
from .status import DriverStatus, RateMeter

_LOG = logging.getLogger(__name__)
_RECV_TIMEOUT_S = 0.05


class DriverState(enum.Enum):
    """Where the driver's state machine is."""

    ENABLING = "enabling"
    RUNNING = "running"
    FAULT = "fault"
    STOPPED = "stopped"


def wheel_to_twist(v_right: float, v_left: float, track_m: float) -> Tuple[float, float]:
    """Wheel speeds [m/s] -> (linear [m/s], angular [rad/s, CCW +]) for axle track ``track_m``."""
    return 0.5 * (v_right + v_left), (v_right - v_left) / track_m


def limit_twist(linear: float, angular: float, max_linear: float, max_angular: float) -> Tuple[float, float]:
    """Scale (linear, angular) by one factor so both are within their limits.

    One common factor keeps the curvature, so the base stays on the planned
    arc instead of cutting it, as independent clamping would.
    """
    scale = 1.0
    if abs(linear) > max_linear:
        scale = max_linear / abs(linear)
    if abs(angular) * scale > max_angular:
        scale = max_angular / abs(angular)
    return linear * scale, angular * scale


@dataclass(frozen=True)
class OdometryReading:
    """Pose and twist estimate. stamp: time.time() of the last feedback [s]."""

    pose: Pose2D
    linear: float
    angular: float
    stamp: float


class BaseDriver:
    """Drives one base over ``bus``; see the module docstring.

    Args:
        bus: an open python-can bus; the caller owns and closes it.
        config: driver parameters.

    Use ``with BaseDriver(bus, cfg) as driver:`` or :meth:`start` / :meth:`close`.
    """

    def __init__(self, bus: can.BusABC, config: DriverConfig = DriverConfig()) -> None:
        self._bus = bus
        self._cfg = config
        self._base = config.base()
        self._period = 1.0 / config.command_rate_hz
        self._lock = threading.Lock()  # state changes and feedback; never held while sending
        self._send_lock = threading.Lock()
        now = time.perf_counter()
        self._state = DriverState.ENABLING
        self._started = now
        self._stop = threading.Event()
        self._stopped = False
        self._threads: Tuple[threading.Thread, ...] = ()
        # latest wheel command, replaced as one tuple: linear, angular (limited), when, sequence
        self._command: Tuple[float, float, Optional[float], int] = (0.0, 0.0, None, 0)
        self._sent_seq = 0
        self._last_send = -math.inf
        self._next_enable = now
        # feedback
        self._system: Optional[fr.SystemState] = None
        self._last_motion: Optional[float] = None
        self._last_motion_stamp: Optional[float] = None
        self._twist = (0.0, 0.0)
        self._last_wheels_at: Optional[Tuple[float, float]] = None  # (stamp, arrival) [s]
        # a larger 0x311 step than the base can drive between two feedback frames is a glitch
        self._odom = Odometry(self._base.track_m,
                              max_step_m=self._base.max_linear_mps * config.feedback_timeout_s)
        self._motors: Dict[int, Dict[str, float]] = {}
        # counters, each written by one thread only (keys fixed up front, so reading is safe)
        self._tx_counts = dict.fromkeys(("tx", "bus_errors_tx", "enable_requests", "feedback_faults"), 0)
        self._rx_counts = dict.fromkeys(("rx", "unknown", "short", "error_frames", "bus_errors_rx"), 0)
        self._rejected = 0
        self._rx_rates = RateMeter(now)
        self._tx_rates = RateMeter(now)
        self._known_ids = frozenset(codec.known_ids())
        samples = config.timing_samples or 1
        self.latencies_s: Deque[float] = collections.deque(maxlen=samples)
        self.periods_s: Deque[float] = collections.deque(maxlen=samples)

    # --- life cycle ------------------------------------------------------------
    def start(self) -> "BaseDriver":
        """Start the tx and rx threads (idempotent)."""
        if not self._threads:
            name = getattr(self._bus, "channel_info", "bus")
            self._threads = (
                threading.Thread(target=self._tx_loop, name=f"can-tx {name}", daemon=True),
                threading.Thread(target=self._rx_loop, name=f"can-rx {name}", daemon=True),
            )
            for thread in self._threads:
                thread.start()
        return self

    def close(self) -> None:
        """Stop streaming, send zero speed, then standby (0x421 b0 = 0); join the threads."""
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
        self._stop.set()
        tx = self._threads[0] if self._threads else None
        if tx is not None:
            tx.join()
        for _ in range(self._cfg.shutdown_zero_frames):
            self._send(fr.MotionCommand(0.0, 0.0))
            time.sleep(self._period)
        self._send(fr.ControlModeCommand(fr.MODE_STANDBY))
        with self._lock:
            self._state = DriverState.STOPPED
        for thread in self._threads[1:]:
            thread.join()

    def __enter__(self) -> "BaseDriver":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    # --- inputs ------------------------------------------------------------------
    def set_wheel_command(self, v_right: float, v_left: float) -> Tuple[float, float]:
        """Command wheel speeds [m/s]; returns the (linear, angular) that will be sent.

        The twist is scaled into the model's limits (keeping the curvature).

        Raises:
            ValueError: a speed is NaN or infinite (the previous command stays
                in force until the command timeout).
        """
        if not (math.isfinite(v_right) and math.isfinite(v_left)):
            with self._lock:
                self._rejected += 1
            raise ValueError(f"wheel command v_right={v_right!r}, v_left={v_left!r} is not finite")
        linear, angular = wheel_to_twist(v_right, v_left, self._base.track_m)
        linear, angular = limit_twist(linear, angular, self._base.max_linear_mps, self._base.max_angular_radps)
        with self._lock:  # callers may be several threads; the tx thread never takes this
            self._command = (linear, angular, time.perf_counter(), self._command[3] + 1)
        return linear, angular

    # --- outputs -----------------------------------------------------------------
    @property
    def state(self) -> DriverState:
        """The state machine's current state."""
        return self._state

    def odometry(self) -> OdometryReading:
        """The current odometry estimate."""
        with self._lock:
            return OdometryReading(self._odom.pose, self._twist[0], self._twist[1],
                                   self._last_motion_stamp or 0.0)

    def thread_cpu_s(self) -> Optional[float]:
        """CPU time [s] the driver's own threads used so far (None where the OS cannot tell)."""
        total = 0.0
        try:
            for thread in self._threads:
                if thread.ident is not None and thread.is_alive():
                    total += time.clock_gettime(time.pthread_getcpuclockid(thread.ident))
        except (AttributeError, OSError):
            return None
        return total

    def status(self) -> DriverStatus:
        """A diagnostics snapshot (see :class:`DriverStatus`)."""
        now = time.perf_counter()
        counts = dict(self._rx_counts)
        counts.update(self._tx_counts)
        counts["bus_errors"] = counts.pop("bus_errors_tx") + counts.pop("bus_errors_rx")
        rates = dict(self._rx_rates.rates)  # each meter is rolled by its own thread
        rates.update(self._tx_rates.rates)
        with self._lock:
            system = self._system
            code = system.error_code if system else 0
            return DriverStatus(
                state=self._state.value,
                control_mode=system.control_mode if system else None,
                vehicle_state=system.vehicle_state if system else None,
                battery_voltage=system.battery_voltage if system else None,
                error_code=code,
                error_words=tuple(codec.error_words(code, self._cfg.error_layout)),
                cmd_timed_out=self._cmd_timed_out(now),
                feedback_age_s=None if self._last_motion is None else now - self._last_motion,
                rates_hz=rates,
                counts=dict(counts, rejected_commands=self._rejected, odometer_resets=self._odom.resets),
                motors={k: dict(v) for k, v in self._motors.items()},
            )

    # --- tx thread -------------------------------------------------------------
    def _tx_loop(self) -> None:
        if self._cfg.tx_realtime_priority > 0:
            make_realtime(self._cfg.tx_realtime_priority)
        next_tick = time.perf_counter()
        while True:
            delay = next_tick - time.perf_counter()
            if (delay > 0 and self._stop.wait(delay)) or self._stop.is_set():
                return
            now = time.perf_counter()
            self._check_feedback(now)
            msg, seq, cmd_time = self._motion_command(now)
            enable = self._enable_due(now)
            fresh = seq != self._sent_seq
            self._send_motion(msg, seq, cmd_time)
            if enable:
                self._send(fr.ControlModeCommand(fr.MODE_CAN))
            shift = self._phase_shift(next_tick, cmd_time) if fresh else 0.0
            next_tick += self._period + shift
            # Late by up to two periods (a busy machine): catch up on the grid, which keeps
            # the rate. Later than that (suspended): resume from now rather than burst.
            if next_tick < now - 2.0 * self._period:
                next_tick = now + self._period

    def _phase_shift(self, tick: float, cmd_time: Optional[float]) -> float:
        """Period correction [s] that moves the tick grid to ``phase_lag_s`` after commands.

        A command stream at the stream's rate then meets a tick just after each
        command (latency ~ the lag, not up to one period), while the bounded
        step keeps the period within ``phase_step_s`` of nominal (rate and jitter).
        """
        if not self._cfg.phase_lock or cmd_time is None:
            return 0.0
        error = (tick - cmd_time) - self._cfg.phase_lag_s
        error = (error + 0.5 * self._period) % self._period - 0.5 * self._period  # nearest tick
        step = self._cfg.phase_step_s
        return -min(max(error, -step), step)

    def _motion_command(self, now: float) -> Tuple[fr.MotionCommand, int, Optional[float]]:
        """The 0x111 to send now (zero unless running, normal and commanded)."""
        linear, angular, cmd_time, seq = self._command  # one atomic read
        system = self._system
        moving = (self._state is DriverState.RUNNING and system is not None
                  and system.vehicle_state == fr.VEHICLE_NORMAL and not self._cmd_timed_out(now, cmd_time))
        if not moving:
            linear = angular = 0.0
        return fr.MotionCommand(linear, angular), seq, cmd_time

    def _cmd_timed_out(self, now: float, cmd_time: Optional[float] = None) -> bool:
        cmd_time = self._command[2] if cmd_time is None else cmd_time
        return cmd_time is None or now - cmd_time > self._cfg.cmd_timeout_s

    def _check_feedback(self, now: float) -> None:
        last = self._last_motion
        if self._state is DriverState.FAULT or now - (self._started if last is None else last) \
                <= self._cfg.feedback_timeout_s:
            return  # the common case, decided without the lock
        with self._lock:
            last = self._started if self._last_motion is None else self._last_motion
            if self._state in (DriverState.FAULT, DriverState.STOPPED) or now - last <= self._cfg.feedback_timeout_s:
                return
            _LOG.warning("%s: no motion feedback (0x221) for %.3f s: fault",
                         getattr(self._bus, "channel_info", "bus"), now - last)
            self._state = DriverState.FAULT
            self._tx_counts["feedback_faults"] += 1
            # No re-baselining of the 0x311 counters here: late feedback on a loaded machine
            # faults too, and each re-baseline dropped the distance driven meanwhile (0.8 m in
            # a 4-robot demo). A reboot's restarted counters are recognised by Odometry.

    def _enable_due(self, now: float) -> bool:
        if self._state is DriverState.RUNNING or now < self._next_enable:
            return False
        self._next_enable = now + self._cfg.enable_period_s
        self._tx_counts["enable_requests"] += 1
        return True

    def _send_motion(self, msg: fr.MotionCommand, seq: int, cmd_time: Optional[float]) -> None:
        before = time.perf_counter()
        self._send(msg)
        after = time.perf_counter()
        if self._cfg.timing_samples:
            if self._last_send > -math.inf:
                self.periods_s.append(before - self._last_send)
            if seq != self._sent_seq and cmd_time is not None:
                self.latencies_s.append(after - cmd_time)
        self._last_send = before
        self._sent_seq = seq
        self._tx_rates.add(fr.MOTION_COMMAND_ID, after)

    def _send(self, msg) -> None:
        """Encode and send; a failure is counted (tx thread, or close() after it ended)."""
        frame = codec.encode(msg)
        message = can.Message(arbitration_id=frame.arbitration_id, data=frame.data, is_extended_id=False)
        try:
            with self._send_lock:
                self._bus.send(message)
        except (can.CanError, OSError) as err:
            self._tx_counts["bus_errors_tx"] += 1
            _LOG.debug("send 0x%03X failed: %s", frame.arbitration_id, err)
            return
        self._tx_counts["tx"] += 1

    # --- rx thread -------------------------------------------------------------
    def _rx_loop(self) -> None:
        if self._cfg.tx_realtime_priority > 1:
            # a normal-priority rx thread preempted while holding the GIL would stall the
            # real-time tx thread (GIL priority inversion): run it just below tx
            make_realtime(self._cfg.tx_realtime_priority - 1)
        while self._state is not DriverState.STOPPED:
            try:
                message = self._bus.recv(_RECV_TIMEOUT_S)
            except (can.CanError, OSError, ValueError) as err:
                self._rx_counts["bus_errors_rx"] += 1
                _LOG.debug("receive failed: %s", err)
                time.sleep(_RECV_TIMEOUT_S)  # a dead socket would otherwise spin
                continue
            if message is None:
                self._rx_rates.roll(time.perf_counter())  # rates fall to zero without traffic
            else:
                self._handle(message)

    def _handle(self, message: can.Message) -> None:
        now = time.perf_counter()
        counts = self._rx_counts
        counts["rx"] += 1
        if message.is_error_frame:
            counts["error_frames"] += 1
            return
        ident = message.arbitration_id
        if message.is_extended_id or message.is_remote_frame or ident not in self._known_ids:
            counts["unknown"] += 1
            return
        try:
            decoded = codec.decode(ident, bytes(message.data))  # pure: outside the lock
        except codec.CodecError:
            counts["short"] += 1
            return
        self._rx_rates.add(ident, now)
        with self._lock:
            self._apply(decoded, now, message.timestamp)

    def _apply(self, msg, now: float, stamp: float) -> None:
        if isinstance(msg, fr.SystemState):
            self._on_system_state(msg)
        elif isinstance(msg, fr.MotionState):
            self._on_motion_state(msg, now, stamp)
        elif isinstance(msg, fr.Odometry):
            if self._cfg.odometry_source == "odometer":
                self._odom.add_wheels(msg.left, msg.right, self._wheel_step_bound(now, stamp))
        elif isinstance(msg, fr.MotorHighSpeed):
            self._motors.setdefault(msg.motor, {}).update(rpm=msg.rpm, current=msg.current)
        elif isinstance(msg, fr.MotorLowSpeed):
            self._motors.setdefault(msg.motor, {}).update(
                driver_voltage=msg.driver_voltage, driver_temperature=msg.driver_temperature,
                motor_temperature=msg.motor_temperature, driver_status=msg.driver_status)

    def _on_system_state(self, msg: fr.SystemState) -> None:
        previous = self._system
        self._system = msg
        if msg.can_mode:
            if self._state is DriverState.ENABLING:
                _LOG.info("base confirmed CAN command mode")
                self._state = DriverState.RUNNING
        elif self._state is DriverState.RUNNING:
            _LOG.warning("base left CAN mode (control mode %d): re-enabling", msg.control_mode)
            self._state = DriverState.ENABLING
            self._next_enable = time.perf_counter()
        if msg.vehicle_state != fr.VEHICLE_NORMAL and (previous is None or previous.vehicle_state != msg.vehicle_state):
            _LOG.warning("base reports vehicle state %d (1 = e-stop)", msg.vehicle_state)

    def _wheel_step_bound(self, now: float, stamp: float) -> float:
        """The largest 0x311 step [m] the base can have driven since the previous reading.

        Frames that arrive late (a loaded machine, a busy bus) carry more distance;
        a fixed bound took them for counter resets and lost it. The gap is the longer
        of the frames' stamps and their arrivals here: a starved stamper (the loopback
        broker) bunches the stamps of frames sent far apart, and one such step lost
        0.9 m in an 8-robot demo. Beyond this bound the step is a reset (reboot) or a glitch.
        """
        when = stamp if stamp > 0 else now
        last, self._last_wheels_at = self._last_wheels_at, (when, now)
        gap = max(when - last[0], now - last[1], 0.0) if last is not None else 0.0
        return self._base.max_linear_mps * (gap + self._cfg.feedback_timeout_s)

    def _on_motion_state(self, msg: fr.MotionState, now: float, stamp: float) -> None:
        wall = stamp if stamp > 0 else time.time()
        if self._last_motion is not None and self._cfg.odometry_source == "motion_state":
            # The frames' own timestamps (kernel, broker or sender) give the interval, so
            # frames that our thread reads late and bunched still integrate right; the
            # arrival times are the fallback. A gap (lost frames, a starved sender) is bridged
            # up to odometry_gap_s: the base drove on meanwhile.
            previous = self._last_motion_stamp or 0.0
            dt = wall - previous if stamp > 0 and previous > 0 and wall > previous else now - self._last_motion
            dt = min(dt, self._cfg.odometry_gap_s)
            # trapezoid: the speed ramps between two reports
            self._odom.add_twist(0.5 * (msg.linear + self._twist[0]), 0.5 * (msg.angular + self._twist[1]), dt)
        self._last_motion = now
        self._last_motion_stamp = wall
        self._twist = (msg.linear, msg.angular)
        if self._state is DriverState.FAULT:
            _LOG.info("motion feedback is back")
            self._state = DriverState.ENABLING
            self._next_enable = now
