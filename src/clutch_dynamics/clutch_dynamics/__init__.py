"""Torsional 9/8-DOF powertrain model of Gkinis et al. (2019) with stick-slip dry-clutch friction, and the dynamics node."""
