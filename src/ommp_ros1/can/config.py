"""Configuration of the base driver, the fake base and the per-model base limits.

Three frozen dataclasses, each loaded with :func:`ommp_ros1.config.from_dict`:

* :class:`BaseModel` -- what one AgileX base model is: speed limits (the SDK-V2X
  table of ``shared/agilex_protocol.md`` section 7), geometry, gear ratio, motor
  count and the feedback periods of section 3.2. The built-in table
  :data:`BASE_MODELS` is mirrored by ``config/base_models.yaml``.
* :class:`DriverConfig` -- the host side (``base_driver``).
* :class:`FakeBaseConfig` -- the simulated base (``fake_base``), fault injection included.

Values the vendor documents do not give (Scout Mini / Tracer geometry, the
acceleration limits) are marked *assumed* next to the table; the paper's robot
(OM-MP Table 1: track 0.45 m, wheel radius 0.0875 m, 2 m/s, wheel acceleration
1.5 m/s^2) is the ``omm_paper`` model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Dict, Optional

from ..config import from_dict, load_yaml
from ..errors import ConfigError
from .realtime import checked_priority


@dataclass(frozen=True)
class BaseModel:
    """One base model's limits and geometry.

    Attributes:
        max_linear_mps: |linear speed| limit [m/s].
        max_angular_radps: |yaw rate| limit [rad/s].
        max_linear_accel_mps2: linear acceleration of the base's speed loop [m/s^2].
        max_angular_accel_radps2: yaw acceleration [rad/s^2].
        track_m: axle track, left to right wheel centre [m].
        wheel_radius_m: wheel radius [m].
        gear_ratio: motor revolutions per wheel revolution.
        motors: motors reporting on 0x251.. / 0x261.. (4 Scout, 2 Tracer).
        system_state_period_s: 0x211 period [s] (Scout 0.1, Tracer 0.02).
        motor_ls_period_s: 0x261.. period [s].
        fast_period_s: 0x221, 0x251.., 0x311 period [s].
        battery_voltage_v: nominal battery voltage the fake base reports [V].
    """

    max_linear_mps: float
    max_angular_radps: float
    max_linear_accel_mps2: float
    max_angular_accel_radps2: float
    track_m: float
    wheel_radius_m: float
    gear_ratio: float
    motors: int = 4
    system_state_period_s: float = 0.1
    motor_ls_period_s: float = 0.1
    fast_period_s: float = 0.02
    battery_voltage_v: float = 26.0

    def validate(self) -> None:
        """Raise ValueError on non-positive limits, geometry or periods."""
        for name in ("max_linear_mps", "max_angular_radps", "max_linear_accel_mps2",
                     "max_angular_accel_radps2", "track_m", "wheel_radius_m", "gear_ratio",
                     "system_state_period_s", "motor_ls_period_s", "fast_period_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not 1 <= self.motors <= 8:
            raise ValueError(f"motors must be in 1..8, got {self.motors}")


# Scout 2.0: limits SDK-V2X, geometry SCOUT-ROS scout_params.hpp, gear 1:32 DOC-SCOUT.
# Scout Mini: limits SDK-V2X, gear 1:4.3 WR-DOCS; track and radius assumed equal to the
#   paper's Table 1 robot (0.45 m, 0.0875 m), whose size and weight match a Scout Mini.
# Tracer: limits SDK-V2X, 0x211 every 20 ms and two motors DOC-TRACER; geometry and the
#   gear ratio assumed. Accelerations of all AgileX models are assumed (undocumented).
BASE_MODELS: Dict[str, BaseModel] = {
    "scout_2": BaseModel(1.5, 0.5235, 1.0, 2.0, 0.58306, 0.165, 32.0, 4, 0.1, 0.1),
    "scout_mini": BaseModel(3.0, 2.5235, 1.5, 3.0, 0.450, 0.0875, 4.3, 4, 0.1, 0.1),
    "tracer": BaseModel(1.8, 1.0, 1.0, 2.0, 0.500, 0.0825, 1.0, 2, 0.02, 0.1),
    # the paper's robot (Table 1); yaw limits are the wheel limits 2 m/s, 1.5 m/s^2 over track / 2
    "omm_paper": BaseModel(2.0, 8.8889, 1.5, 6.6667, 0.45, 0.0875, 4.3,
                           4, 0.1, 0.1),
}


def load_base_models(path: str | Path) -> Dict[str, BaseModel]:
    """Read a ``base_models.yaml`` (model name -> BaseModel fields).

    Raises:
        ConfigError: unreadable file, not a mapping, unknown key or bad value
            (the message names the file and the model).
    """
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of model name to limits")
    return {str(name): from_dict(BaseModel, entry, f"{path}:{name}") for name, entry in data.items()}


def resolve_model(name: str, models: Optional[Dict[str, BaseModel]] = None) -> BaseModel:
    """The :class:`BaseModel` called ``name``.

    Raises:
        ConfigError: no such model (the valid names are listed).
    """
    table = BASE_MODELS if models is None else models
    if name not in table:
        raise ConfigError(f"unknown base model {name!r}; valid: {', '.join(sorted(table))}")
    return table[name]


@dataclass(frozen=True)
class DriverConfig:
    """The host-side driver (``BaseDriver``).

    Attributes:
        model: base model name (a key of :data:`BASE_MODELS`).
        track_m: axle track for the wheel -> twist conversion [m]; None = the model's.
        max_linear_mps, max_angular_radps: tighter limits than the model's; None = the model's.
        command_rate_hz: 0x111 stream rate [Hz] (the paper's f_con = 200 Hz).
        phase_lock: shift the tick grid toward just after command arrivals, so a
            command stream at the stream's rate is sent with little latency.
        phase_lag_s: target delay of a tick after a command [s] (margin for the
            command stream's jitter).
        phase_step_s: largest grid shift per period [s] (bounds the extra
            jitter and keeps the rate within step / period of nominal).
        tx_realtime_priority: SCHED_FIFO priority (1-99) of the 0x111 thread (the rx
            thread gets one less, so that it never holds the GIL preempted); 0 keeps
            the normal scheduler. Needs CAP_SYS_NICE (or an rtprio limit); without it
            the driver warns and runs normally. On by default: in an 8-robot ROS fleet
            on 2 cores the rospy node's other threads starved the normal-priority tick
            (bus means 194-196 Hz, 1-s windows down to 157 Hz; with 10: 199-200 Hz).
            The ``base_driver`` node also gives its rospy threads SCHED_RR N - 2.
        cmd_timeout_s: no wheel command for this long -> zero-speed frames [s].
        feedback_timeout_s: no 0x221 for this long -> fault, zero speed [s].
        enable_period_s: 0x421 re-send period while the base is not in CAN mode [s].
        odometry_source: ``motion_state`` (integrate 0x221, like the vendor nodes) or
            ``odometer`` (differences of the cumulative 0x311 wheel distances).
        odometry_gap_s: 0x221 reports up to this far apart are bridged by the mean of
            their speeds; a longer gap counts only this long [s]. Capped at
            ``feedback_timeout_s`` (0.2 s), a fake base starved for 0.8 s on a loaded
            machine left odometry 0.9 m behind the base, and its planner drove it into
            another robot it thought 0.9 m further away.
        error_layout: 0x211 error-bit layout for words (``sdk``, ``early``, ``hunter``).
        shutdown_zero_frames: zero-speed frames sent on shutdown before standby.
        timing_samples: latency / period samples kept for the benchmark (0 = none).
    """

    model: str = "scout_mini"
    track_m: Optional[float] = None
    max_linear_mps: Optional[float] = None
    max_angular_radps: Optional[float] = None
    command_rate_hz: float = 200.0
    phase_lock: bool = True
    phase_lag_s: float = 0.0005
    phase_step_s: float = 0.00005
    tx_realtime_priority: int = 10
    cmd_timeout_s: float = 0.1
    feedback_timeout_s: float = 0.2
    enable_period_s: float = 0.1
    odometry_source: str = "motion_state"
    odometry_gap_s: float = 1.0
    error_layout: str = "sdk"
    shutdown_zero_frames: int = 3
    timing_samples: int = 0

    def validate(self) -> None:
        """Raise ValueError on an unknown model or source, or non-positive timing."""
        if self.model not in BASE_MODELS:
            raise ValueError(f"unknown base model {self.model!r}; valid: {', '.join(sorted(BASE_MODELS))}")
        if self.odometry_source not in ("motion_state", "odometer"):
            raise ValueError(f"odometry_source must be motion_state or odometer, got {self.odometry_source!r}")
        if self.error_layout not in ("sdk", "early", "hunter"):
            raise ValueError(f"error_layout must be sdk, early or hunter, got {self.error_layout!r}")
        for name in ("command_rate_hz", "cmd_timeout_s", "feedback_timeout_s", "enable_period_s",
                     "odometry_gap_s"):
            _positive(name, getattr(self, name))
        for name in ("track_m", "max_linear_mps", "max_angular_radps"):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name))
        half_period = 0.5 / self.command_rate_hz
        if not (0 <= self.phase_lag_s < half_period and 0 <= self.phase_step_s < 0.1 * half_period):
            raise ValueError("phase_lag_s must be in [0, half a period) and phase_step_s below 5 % of a period")
        checked_priority(self.tx_realtime_priority, "tx_realtime_priority")
        if self.shutdown_zero_frames < 1 or self.timing_samples < 0:
            raise ValueError("shutdown_zero_frames must be >= 1 and timing_samples >= 0")

    def base(self) -> BaseModel:
        """The model's limits with this config's overrides applied."""
        model = BASE_MODELS[self.model]
        overrides = {name: getattr(self, name) for name in ("track_m", "max_linear_mps", "max_angular_radps")
                     if getattr(self, name) is not None}
        return replace(model, **overrides)


@dataclass(frozen=True)
class FakeBaseConfig:
    """The simulated base (``FakeBase``), with fault injection.

    Attributes:
        model: base model name (limits, geometry, feedback periods).
        sim_rate_hz: kinematics integration rate [Hz] (>= 200).
        command_timeout_s: no 0x111 for this long -> the base stops by itself [s]
            (the vendor's 500 ms receive timeout).
        boot_mode: control mode after power-on / reboot (0 standby, like the real bases).
        loss_probability: probability that any frame, in or out, is lost [0..1].
        latency_s: extra delay of every outgoing frame [s] (resolution: one sim tick).
        vehicle_state: 0 normal, 1 e-stop, 2 exception at start.
        error_code: 0x211 error bits at start (``(b4 << 8) | b5``).
        reboot_s: silence during an injected reboot [s].
        pulses_per_rev: encoder counts per motor revolution (undocumented; assumed).
        x_m, y_m, yaw_rad: initial true pose.
        seed: random seed of the frame-loss draw.
    """

    model: str = "scout_mini"
    sim_rate_hz: float = 200.0
    command_timeout_s: float = 0.5
    boot_mode: int = 0
    loss_probability: float = 0.0
    latency_s: float = 0.0
    vehicle_state: int = 0
    error_code: int = 0
    reboot_s: float = 0.5
    pulses_per_rev: int = 1024
    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0
    seed: int = 0

    def validate(self) -> None:
        """Raise ValueError on an unknown model or out-of-range injection."""
        if self.model not in BASE_MODELS:
            raise ValueError(f"unknown base model {self.model!r}; valid: {', '.join(sorted(BASE_MODELS))}")
        if not self.sim_rate_hz >= 200.0:
            raise ValueError(f"sim_rate_hz must be >= 200, got {self.sim_rate_hz}")
        if not 0.0 <= self.loss_probability <= 1.0:
            raise ValueError(f"loss_probability must be in [0, 1], got {self.loss_probability}")
        for name in ("latency_s", "reboot_s"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        _positive("command_timeout_s", self.command_timeout_s)
        if self.vehicle_state not in (0, 1, 2) or not 0 <= self.error_code <= 0xFFFF:
            raise ValueError("vehicle_state must be 0, 1 or 2 and error_code in 0..0xFFFF")
        if not 0 <= self.boot_mode <= 0xFF or self.pulses_per_rev < 1:
            raise ValueError("boot_mode must be a byte and pulses_per_rev >= 1")

    def base(self) -> BaseModel:
        """The simulated model."""
        return BASE_MODELS[self.model]


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
