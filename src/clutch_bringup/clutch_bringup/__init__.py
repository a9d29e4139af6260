"""Launch files, scenario configurations, the offline coupled simulation and the suite runner of clutch-hil."""
