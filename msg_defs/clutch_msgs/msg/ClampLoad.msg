# The driver's command for the powertrain: clutch clamp load, and optionally engine torque
# demand and service brake. Published by the profile player or by any external
# controller; the dynamics node treats every field as untrusted input.

# stamp: the time from which this command applies (zero-order hold until the next
# command): simulated time (/clock) in lockstep, this machine's system clock in realtime;
# frame_id unused.
std_msgs/Header header

# Axial clamp (normal) load on the friction faces [N]; >= 0, 0 = clutch open.
float64 clamp_load

# Clutch pedal position [0..1]: 0 = pedal released (full clamp load), 1 = pedal fully
# depressed (clutch open). NaN when the source does not know it (e.g. a controller that
# commands clamp load directly).
float64 pedal_position

# Engine torque demand [N m], used when engine_torque_commanded is true: the mean crank
# torque T_m the driver or controller asks for (Eq. 29); negative = engine braking, at
# most the engine's motoring torque. The engine's full-load curve and idle governor apply
# (dynamics node). Not commanded (the default): the dynamics node's engine_mean_torque_Nm.
bool engine_torque_commanded
float64 engine_torque_demand

# Service brake torque at the wheels, all wheels together [N m], >= 0; 0 (the default) =
# no braking. The dynamics node clamps it to its max_brake_torque_Nm.
float64 brake_torque

# Who commands the clutch, e.g. "profile_player" or the name of an external controller.
# The dynamics node accepts only its configured source (parameter accepted_source_id).
string source_id
