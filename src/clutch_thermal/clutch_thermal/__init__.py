"""Lumped thermal network of the dry clutch (friction disc, flywheel, pressure plate) of Gkinis et al. (2019), and the thermal node."""
