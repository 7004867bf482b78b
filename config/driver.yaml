# base_driver parameters (ommp_ros1.can.config.DriverConfig); load under the node's ~driver.
# The bus itself is ~bus (python-can keywords), e.g. on a robot:
#   bus: {interface: socketcan, channel: can0, bitrate: 500000}
# and on the loopback broker (can_bus node):
#   bus: {interface: socketcand, host: 127.0.0.1, port: 29536, channel: robot_0}
model: scout_mini            # a key of config/base_models.yaml
# track_m: 0.45              # axle track [m]; absent = the model's
# max_linear_mps: 2.0        # tighter limits than the model's; absent = the model's
# max_angular_radps: 2.0     # (no nulls here: the ROS parameter server cannot hold them)
command_rate_hz: 200.0       # 0x111 stream (the paper's control frequency f_con)
phase_lock: true             # align the 200 Hz grid just after command arrivals
phase_lag_s: 0.0005
phase_step_s: 0.00005        # at most 1 % of a period per period
tx_realtime_priority: 10     # SCHED_FIFO 1-99 for the 0x111 thread (needs CAP_SYS_NICE, else a warning); 0 = off
cmd_timeout_s: 0.1           # no wheel command -> zero-speed frames
feedback_timeout_s: 0.2      # no 0x221 -> fault
enable_period_s: 0.1         # 0x421 re-send while the base is not in CAN mode
odometry_source: motion_state  # or odometer (0x311)
odometry_gap_s: 1.0          # 0x221 gaps up to this long are bridged (mean of the speeds at both ends)
error_layout: sdk            # or early (2020 Scout V2 firmware), hunter
shutdown_zero_frames: 3
timing_samples: 0
