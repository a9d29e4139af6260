"""The package's process executables, light to import: each catches Ctrl-C / SIGTERM before
its seconds of imports (clutch_common.entry)."""
from clutch_common.entry import run


def composed_suite():
    return run('clutch_bringup.composed_suite:main')


def run_suite():
    return run('clutch_bringup.run_suite:main')
