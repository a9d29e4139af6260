# Bulk temperatures of the clutch lumped thermal network (Gkinis et al. 2019,
# Eqs. 32-36) and the cumulative heat flows that close its energy balance:
#   heat_generated = heat_stored + heat_convected + heat_conducted_out   (to round-off)
# Temperatures in degC like sensor_msgs/Temperature; heat [J] since the start.

# stamp: simulation time [s] of these temperatures (that of the clutch_contact consumed).
std_msgs/Header header

# Bulk temperature of the friction disc / lining [degC].
float64 disc_temperature

# Bulk temperature of the flywheel [degC].
float64 flywheel_temperature

# Bulk temperature of the pressure plate [degC].
float64 pressure_plate_temperature

# Cumulative frictional heat generated at the interfaces [J].
float64 heat_generated

# Heat stored in the three bodies, sum of m c (T - T_initial) [J].
float64 heat_stored

# Cumulative heat convected to the air from all exposed faces and rims [J].
float64 heat_convected

# Cumulative heat conducted out of the network to the crankshaft / transmission [J].
float64 heat_conducted_out

# Lining model the thermal network uses ("new" / "worn"); must match clutch_contact.lining.
string lining
