# Friction coefficient of the clutch linings against the pressure-plate steel,
# Gkinis, Rahmani & Rahnejat (2019), Table 1: mu = intercept - slope * v, v the sliding
# speed [m/s], one regressed line per disc temperature. The intercept is the static
# coefficient (paper, Section 4). Between temperatures mu is interpolated linearly;
# outside 20-90 degC the nearest line is held (the paper gives no data there).
source: Gkinis, Rahmani & Rahnejat (2019), Table 1
linings:
  new:
    temperature [degC]: [20.0, 40.0, 60.0, 90.0]
    intercept [-]: [0.48, 0.49, 0.48, 0.47]
    slope [s/m]: [0.0210, 0.0191, 0.0178, 0.0167]
  worn:
    temperature [degC]: [20.0, 40.0, 60.0, 90.0]
    intercept [-]: [0.32, 0.32, 0.31, 0.34]
    slope [s/m]: [0.00189, 0.00452, 0.00761, 0.00436]
