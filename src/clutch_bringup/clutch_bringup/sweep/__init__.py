"""Sweeps: operating maps of the offline coupled model, run on Dask (no ROS), one module a
part, from the command down: ``cli`` (the ``sweep`` executable), ``run`` (the points on Dask
or in this process), ``cluster`` (the long-lived local cluster and the sweeps' own),
``worker`` (the workers' preload), ``maps`` (PNG figures), ``region`` (the map data and the
operating region), ``store`` (the results directory), ``point`` (one point where it runs),
``file`` (a sweep file, checked whole) and ``axes`` (what an axis changes and its valid
range). Nothing is imported here: ``cluster`` and ``worker`` start without the models."""
