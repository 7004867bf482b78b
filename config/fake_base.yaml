# fake_base parameters (ommp_ros1.can.config.FakeBaseConfig); load under the node's ~fake_base.
model: scout_mini
sim_rate_hz: 200.0           # kinematics integration (>= 200)
command_timeout_s: 0.5       # the vendor's 0x111 receive timeout
boot_mode: 0                 # standby after power-on, like the real bases
loss_probability: 0.0        # fault injection: frame loss, in and out [0..1]
latency_s: 0.0               # fault injection: delay of every outgoing frame [s]
vehicle_state: 0             # 1 = start e-stopped
error_code: 0                # 0x211 error bits at start
reboot_s: 0.5                # silence of an injected reboot [s]
pulses_per_rev: 1024         # encoder counts per motor revolution (assumed)
x_m: 0.0
y_m: 0.0
yaw_rad: 0.0
seed: 0
