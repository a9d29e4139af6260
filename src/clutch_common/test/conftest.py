"""clutch_common's tests run under the repository's test harness, tests/harness.py."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / 'tests'))
import harness  # noqa: E402


def pytest_configure(config):
    harness.register(config)
