# Clamp-load command for the dry clutch. Published by the profile player or by any
# external controller; the dynamics node treats every field as untrusted input.

# stamp: simulation time [s] from which this command applies (zero-order hold until
# the next command); frame_id unused.
std_msgs/Header header

# Axial clamp (normal) load on the friction faces [N]; >= 0, 0 = clutch open.
float64 clamp_load

# Clutch pedal position [0..1]: 0 = pedal released (full clamp load), 1 = pedal fully
# depressed (clutch open). NaN when the source does not know it (e.g. a controller that
# commands clamp load directly).
float64 pedal_position

# Who commands the clutch, e.g. "profile_player" or the name of an external controller.
# The dynamics node accepts only its configured source (parameter accepted_source_id).
string source_id
