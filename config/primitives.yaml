# Forward-arc motion primitive library (arcnav::LibraryOptions; docs/primitives.md).
# Every key is optional; these are the defaults. Units are in the names.
speed_mps: 3.0                 # forward speed v_x of every primitive, > 0
omega_count: 15                # yaw rates in Ω, positive and odd (keeps ω = 0)
max_lateral_accel_mps2: 3.0    # |ω| <= this / v_x
max_yaw_rate_radps: 1.5        # and |ω| <= this
vz_values_mps: [0.0]           # V_z; the paper uses {0} in simulation
duration_s: 2.0                # primitive duration T
yaw_ramp_s: 0.3                # yaw-rate ramp to ω
sample_spacing_m: 0.15         # collision-sample spacing, <= r_coll / 2
stop:                          # stopping primitive (command (0, 0, 0))
  max_decel_mps2: 5.0          # bound on |a|
  max_jerk_mps3: 20.0          # bound on |j|
  min_duration_s: 0.5          # shortest stop
  max_duration_s: 10.0         # longest stop the lengthening may reach
  yaw_ramp_s: 0.3              # yaw-rate ramp to zero
