"""tests/ (the tests of the whole workspace: the ros tier, the installed executables) run
under the repository's test harness, tests/harness.py."""
import harness


def pytest_configure(config):
    harness.register(config)
