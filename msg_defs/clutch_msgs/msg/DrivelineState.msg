# State of the torsional driveline model (Gkinis et al. 2019, Eqs. 1-20), one entry per
# generalised coordinate of the topology (the paper's powertrain: engine, flywheel,
# clutch_disc, gearbox, differential, left_half_shaft, left_wheel, right_half_shaft,
# right_wheel). While the clutch is locked the flywheel and the disc carry the same
# angle and speed. Sign convention: REP 103 right hand, positive = engine rotation.

# stamp: simulation time [s] of this state.
std_msgs/Header header

# Names of the generalised coordinates, in the order of the arrays below.
string[] inertia_names

# Angle of each coordinate [rad] (accumulated, not wrapped).
float64[] angle

# Angular velocity of each coordinate [rad/s].
float64[] angular_velocity

# Angular acceleration of each coordinate [rad/s^2].
float64[] angular_acceleration

# Engine torque T_e = T_m + T_p acting on the engine inertia [N m] (Eqs. 29-30).
float64 engine_torque

# Total resistive road-load torque T_0 at the wheels [N m] (Eqs. 26-28), split T_0/2
# to each wheel.
float64 resistive_torque

# Vehicle speed [m/s]: mean wheel speed times the wheel radius.
float64 vehicle_speed
