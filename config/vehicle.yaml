# Vehicle: the paper's 2.8 kg quadrotor and its cascaded controller (DESIGN §7).
# Every value here equals the built-in default; docs/vehicle.md gives each one's source.
# Load with arcnav::LoadVehicleParamsFile, or LoadOptions<VehicleParams>(node, "vehicle").
radius_m: 0.3                               # the collision sphere; planners derive their sizes
quadrotor:
  mass_kg: 2.8                              # the paper's platform
  inertia_kgm2: [0.030, 0.030, 0.056]       # PX4 x500 (2.0 kg) scaled by mass
  arm_length_m: 0.25                        # centre to rotor axis (x500)
  rotor_torque_per_thrust_m: 0.016          # k_m / k_f (x500 moment constant)
  motor_time_constant_s: 0.03               # first-order lag (DESIGN: 20-50 ms)
  rotor_thrust_min_N: 0.0
  rotor_thrust_max_N: 17.0                  # 4 x 17 N: thrust-to-weight 2.48
  drag_coefficient_Ns2pm2: [0.06, 0.06, 0.10]  # 1/2 rho Cd A per body axis
  max_body_rate_radps: [5.0, 5.0, 3.0]      # roll, pitch, yaw
  gravity_mps2: 9.81
  physics_rate_hz: 1000.0                   # RK4 step 1 ms (>= 500 Hz)
controller:
  kp_position_per_s2: [6.5, 6.5, 15.0]      # RotorPy Lee SE(3)
  kd_velocity_per_s: [4.0, 4.0, 9.0]        # RotorPy Lee SE(3)
  k_attitude_per_s: [10.0, 10.0, 5.0]
  k_rate_per_s: [25.0, 25.0, 12.0]
  max_tilt_rad: 0.7853981633974483          # 45 deg (PX4 default)
  min_collective_accel_mps2: 1.0
  max_collective_fraction: 0.85
  outer_rate_hz: 100.0
  jerk_feedforward: true
