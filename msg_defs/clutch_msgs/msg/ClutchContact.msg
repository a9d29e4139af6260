# Friction contact of the dry clutch (Gkinis et al. 2019, Eq. 31).
# Heat sign convention (the one coupling between dynamics and thermal): friction_power
# is the mechanical power dissipated at the friction interfaces, >= 0, entering the
# clutch thermal network as heat. friction_work is its time integral since the start;
# the thermal node takes the heat of a period as the difference of friction_work
# between consecutive messages, so no energy is lost between the two nodes.

uint8 STATE_OPEN=0
uint8 STATE_SLIPPING_FORWARD=1
uint8 STATE_LOCKED=2
uint8 STATE_SLIPPING_BACKWARD=3

# stamp: simulation time [s] of this contact state.
std_msgs/Header header

# Friction mode: one of the STATE_* constants. Forward = flywheel faster than disc.
uint8 state

# Friction torque T_f transmitted from the flywheel to the disc [N m] (Eq. 31, all faces).
float64 friction_torque

# Angular velocity of the driving faces (flywheel and pressure plate) [rad/s].
float64 flywheel_speed

# Angular velocity of the friction disc [rad/s].
float64 disc_speed

# Slip speed, flywheel_speed minus disc_speed [rad/s].
float64 slip_speed

# Sliding speed at the mean friction radius [m/s] (the v of Table 1).
float64 sliding_speed

# Friction coefficient in use [-] (Table 1, kinetic while slipping, static while locked).
float64 friction_coefficient

# Clamp load in use after input validation [N].
float64 clamp_load

# Lining (friction disc) temperature used for the friction coefficient [degC].
float64 lining_temperature

# Instantaneous frictional power = friction_torque * slip_speed [W], >= 0.
float64 friction_power

# Cumulative friction work since the start of the simulation [J].
float64 friction_work

# Lining model in use, e.g. "new", "worn" or the path of a user table.
string lining
