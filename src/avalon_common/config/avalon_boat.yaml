# AVALON boat parameters for avalon_common.core.model (thesis ch. 2). SI units, radians.
# Flat mapping of BoatParams fields; any key left out keeps its built-in default, an
# unknown key is an error. Geometry is relative to the hull's reference centre
# (x forward, y to starboard).

# Hull and mass
length_m: 3.95              # L: hull windage (L^2, L^3) and wave forces
beam_m: 1.0                 # B: waterline beam for the wave forces
hull_draft_m: 0.15          # T: canoe-body draft in the wave pressure integral
mass_kg: 400.0              # m
inertia_z_kgm2: 500.0       # I_z

# Sail: balanced rig, boom angle + to starboard, free to turn through 360 deg
sail_area_m2: 8.0
mast_x_m: 0.25              # mast (rotation axis) ahead of the reference centre
sail_ce_dist_m: 0.25        # centre of effort behind the mast along the boom (fig. 7)
sail_ce_height_m: 1.8       # CE height above the centre of lateral resistance (heel arm)
sail_cl_slope: 4.5          # 1/rad, attached-flow lift slope
sail_stall_rad: 0.38        # stall transition centre (about 22 deg; c_l max 1.16 at 18 deg)
sail_stall_width_rad: 0.06
sail_cd0: 0.06
sail_cd_induced: 0.10       # c_d = c_d0 + k c_l^2 before stall
sail_cd_flat: 1.3           # flat-plate normal-force coefficient after stall
sail_limit_rad: 3.141592653589793

# Twin rudders: left (port) at y = -rudder_y_m, right (starboard) at +rudder_y_m
rudder_area_m2: 0.07        # each
rudder_x_m: -1.6            # aft of the reference centre
rudder_y_m: 0.3
rudder_limit_rad: 0.52      # +-30 deg
rudder_cl_slope: 2.2
rudder_stall_rad: 0.78      # low aspect ratio: c_l rises up to about 38 deg (c_l max 1.3)
rudder_stall_width_rad: 0.07
rudder_cd0: 0.012
rudder_cd_induced: 0.22
rudder_cd_flat: 1.2
heel_rudder_area: true      # eq. 39: the windward rudder lifts out with heel
heel_rudder_out_rad: 0.6    # beta_max: heel at which the windward rudder is fully out

# Damping (eq. 10), tuned for about 6 kn on a reach in 13-14 kn of true wind, small drift
damp_surge: 23.0            # N s^2/m^2
damp_sway: 5000.0           # N s^2/m^2, keel
damp_yaw: 400.0             # N m s^2
damp_surge_lin: 5.0         # N s/m
damp_sway_lin: 50.0         # N s/m
damp_yaw_lin: 20.0          # N m s
hull_speed_ms: 3.0          # above it: extra -damp_surge_wave (u - hull_speed)^2
damp_surge_wave: 300.0      # N s^2/m^2
thrust_n: 0.0               # engine thrust along the bow (0: a sailing boat; the motoring test rig sets it)

# Hull windage: c_X = -cx cos(g), c_Y = -cy sin(g), c_N = -cn sin(2 g), g = relative wind angle
wind_cx: 0.03
wind_cy: 0.08
wind_cn: 0.01

# Heel: first-order lag towards the quasi-static heel (heel_tau_s 0 = quasi-static)
metacentric_height_m: 0.7   # GM, righting moment m g GM sin(heel)
heel_tau_s: 1.0

# Rudder servos: the power model of avalon_common.core.servo_power (the dynamics do not use
# these). Servo torque = rudder force * hinge arm (the centre of pressure aft of the stock);
# electrical power = idle + |torque * rudder rate| / efficiency (no regeneration).
servo_hinge_arm_m: 0.02     # m, centre of pressure aft of the rudder stock (negative: ahead)
servo_gear_efficiency: 0.5  # motor and gearbox, mechanical over electrical power, (0, 1]
servo_idle_w: 0.3           # W, one servo at rest (electronics, holding current)

# Media
rho_air: 1.23
rho_water: 1025.0
gravity: 9.81
