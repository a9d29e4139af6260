"""Dask worker preload of the sweeps (``preload=['clutch_bringup.sweep.worker']``): a
worker that starts loads the sweep code and numba's compiled kernels (the step generated
for the paper's driveline, the thermal network's step, the coupled loop) from the disk
cache before it takes its first point, and never compiles them (scripts/setup.sh did).
A worker of an existing cluster that was started without it loads them at its first point.
"""


def dask_setup(worker):
    from clutch_bringup.sweep.point import warm_up
    warm_up()
