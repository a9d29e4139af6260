"""The package's node executables, light to import: each catches Ctrl-C / SIGTERM before
its seconds of imports (clutch_common.entry)."""
from clutch_common.entry import run


def recorder():
    return run('clutch_bag.recorder:main')


def player():
    return run('clutch_bag.player:main')


def foxglove_bridge():
    return run('clutch_bag.foxglove_bridge:main')
