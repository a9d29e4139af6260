"""The package's node executables, light to import: each catches Ctrl-C / SIGTERM before
its seconds of imports (clutch_common.entry)."""
from clutch_common.entry import run


def thermal_node():
    return run('clutch_thermal.thermal_node:main')
