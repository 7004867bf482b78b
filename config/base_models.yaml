# Per-model limits and geometry of the AgileX bases (ommp_ros1.can.config.BaseModel).
# Sources: shared/agilex_protocol.md. Speed limits: ugv_sdk v2.x (SDK-V2X). Scout 2.0
# geometry: scout_ros scout_params.hpp; gear 1:32 (Scout manual), Scout Mini 1:4.3 (Weston
# Robot docs). ASSUMED (not in vendor documents): Scout Mini track/radius (= the paper's
# Table 1 robot), Tracer geometry and gear, every acceleration limit.
# Periods [s]: 0x211 (system_state), 0x26x (motor_ls), 0x221/0x25x/0x311 (fast).
scout_2:
  max_linear_mps: 1.5
  max_angular_radps: 0.5235
  max_linear_accel_mps2: 1.0
  max_angular_accel_radps2: 2.0
  track_m: 0.58306
  wheel_radius_m: 0.165
  gear_ratio: 32.0
  motors: 4
  system_state_period_s: 0.1
  motor_ls_period_s: 0.1
  fast_period_s: 0.02
  battery_voltage_v: 26.0
scout_mini:
  max_linear_mps: 3.0
  max_angular_radps: 2.5235
  max_linear_accel_mps2: 1.5
  max_angular_accel_radps2: 3.0
  track_m: 0.45
  wheel_radius_m: 0.0875
  gear_ratio: 4.3
  motors: 4
  system_state_period_s: 0.1
  motor_ls_period_s: 0.1
  fast_period_s: 0.02
  battery_voltage_v: 26.0
tracer:
  max_linear_mps: 1.8
  max_angular_radps: 1.0
  max_linear_accel_mps2: 1.0
  max_angular_accel_radps2: 2.0
  track_m: 0.5
  wheel_radius_m: 0.0825
  gear_ratio: 1.0
  motors: 2
  system_state_period_s: 0.02   # the Tracer sends 0x211 every 20 ms
  motor_ls_period_s: 0.1
  fast_period_s: 0.02
  battery_voltage_v: 26.0
omm_paper:                      # the OM-MP paper's robot, Table 1 (2 m/s, 1.5 m/s^2 per wheel)
  max_linear_mps: 2.0
  max_angular_radps: 8.8889
  max_linear_accel_mps2: 1.5
  max_angular_accel_radps2: 6.6667
  track_m: 0.45
  wheel_radius_m: 0.0875
  gear_ratio: 4.3
  motors: 4
  system_state_period_s: 0.1
  motor_ls_period_s: 0.1
  fast_period_s: 0.02
  battery_voltage_v: 26.0
