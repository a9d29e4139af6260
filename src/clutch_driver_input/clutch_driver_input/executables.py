"""The package's node executables, light to import: each catches Ctrl-C / SIGTERM before
its seconds of imports (clutch_common.entry)."""
from clutch_common.entry import run


def profile_player():
    return run('clutch_driver_input.profile_player:main')
