# Parameters of the live twin node `drillriser` (load with
#   drillriser node --ros-args --params-file config/drillriser.yaml).
# Every value here is the built-in default; docs/ros_interface.md describes each one.
# Floating-point parameters must be written with a decimal point (2.0, not 2).
drillriser:
  ros__parameters:
    case_file: ""                 # empty: config/cases/paper_2000m.yaml
    frame_id: well
    hardware_id: drillriser_twin
    time_step: 0.0                # s; 0: the case's time.step
    publish_rate: 10.0            # Hz
    diagnostics_period: 1.0       # s (also at once on any level change)
    markers:
      enabled: true
      exaggeration: 10.0          # lateral deflection scale
    solver:
      error_hold: 10.0            # s
      lag_warn: 1.0               # s: WARN above this lag behind the node clock
      lag_error: 5.0              # s: ERROR above this lag
      resync_lag: 10.0            # s: skip ahead (resync at the latest inputs) above this lag
      failures_to_resync: 5       # failed steps in a row that resynchronise the twin
      max_flex_joint_angle_deg: 45.0   # beyond: an absurd state, resynchronised
      cpu_latency_us: -1               # us; -1 leaves the idle states alone (docs/ros_interface.md)
    inputs:
      vessel_offset: {timeout: 2.0}      # s
      wave: {timeout: 30.0}
      current: {timeout: 30.0}
      current_profile: {timeout: 60.0}
      wind: {timeout: 30.0}
      vessel_fix: {timeout: 2.0}
      vessel_imu: {timeout: 2.0}
      vessel_odometry: {timeout: 2.0}
      hook_load: {timeout: 10.0}
      weight_on_bit: {timeout: 10.0}
      rotary_speed: {timeout: 10.0}
      mud_density: {timeout: 60.0}
      tensioner_load: {timeout: 10.0}
      measured_joints: {timeout: 5.0}    # riser/measured/joint_states
      measured_inclinations: {timeout: 5.0}  # riser/measured/inclinations
      position_source: offset     # offset | fix | odometry
      max_position_sigma: 5.0     # m, horizontal sigma of a vessel/fix
      max_hook_load: 20000000.0   # N
      max_weight_on_bit: 5000000.0  # N
      max_rotary_speed: 400.0     # rev/min
      min_mud_density: 800.0      # kg/m^3
      max_mud_density: 2700.0     # kg/m^3
      max_tensioner_load: 50000000.0  # N
      max_measured_angle_deg: 20.0  # deg, each axis of riser/measured/joint_states
      operating_interval: 1.0     # s between two operating changes from the drilling inputs
      rotary_speed_step: 5.0      # rev/min: smallest rotary speed change applied (a resync)
      rotary_speed_interval: 30.0  # s between two applied rotary speed changes
      max_offset_fraction: 0.2    # of water depth
      max_heave: 15.0             # m, up or down: vessel/offset z (the riser top's heave)
      max_wave_height: 30.0       # m
      max_wave_period: 40.0       # s
      max_current_speed: 5.0      # m/s
      max_wind_speed: 80.0        # m/s
      min_wave_period: 1.0        # s
      max_wave_steepness: 0.14285714285714285  # H/L, breaking limit 1/7
      max_stamp_future: 1.0       # s ahead of the node clock
      frames: [""]                # e.g. ["vessel_ref 10.0 -5.0 90.0"]: NAME X_M Y_M YAW_DEG
      jump_margin: 5.0            # m, on top of case vessel.max_speed x elapsed
      reject_hold: 10.0           # s
    alarms:
      mode: drilling              # drilling | connected_non_drilling
      warn_fraction: 0.8
      hysteresis_fraction: 0.05
      mean_window: 60.0           # s
      drilling:
        mean_flex_joint_angle_deg: 2.0   # API RP 16Q
        max_flex_joint_angle_deg: 4.0    # API RP 16Q
        von_mises_fraction: 0.4          # of yield, API RP 16Q
      connected_non_drilling:
        available_rotation_deg: 10.0     # flex joint rating
        rotation_fraction: 0.9           # API RP 16Q
        von_mises_fraction: 0.67         # of yield, API RP 16Q
      top_tension:
        tensioners: 6
        tensioners_out: 1
        reduction_factor: 0.9
        weight_tolerance_factor: 1.05
        buoyancy_tolerance_factor: 0.96
      min_effective_tension: 0.0         # N
      contact:
        force_per_length: 5000.0         # N/m (project default)
        wear_energy_per_length: 10000000.0  # J/m (project default)
      drillstring:
        von_mises_fraction: 0.9          # of drill-pipe yield (API RP 7G 0.9, unconfirmed)
      model_validity_angle_deg: 12.8     # small-rotation theory within 1 % (docs/validation.md)
    # operating.* default to the case's values; set them here or live:
    #   operating: {riser_top_tension_ratio: 1.2, drillstring_top_tension_ratio: 1.0,
    #               weight_on_bit: 0.0}
    # or the top tensions in newtons (> 0 is used instead of the ratio):
    #   operating: {riser_top_tension: 1.5e6, drillstring_top_tension: 5.5e5}
