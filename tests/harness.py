"""The test harness of clutch-hil: a pytest plugin for every test of the repository, those
of tests/ and those beside each package (src/<package>/test), whether pytest runs from the
repository's top (make test, scripts/test.sh) or colcon test runs one package. Each test
directory's conftest.py registers it (register(config): once per session, however many
test directories are collected); test modules import its helpers from here (`from harness
import executable`), never from a conftest (every test directory has a module of that name).

Every test module gets a ROS_DOMAIN_ID of its own (an flock on a file per domain id, so
parallel runs on one machine never share a DDS domain, and domains are handed out round
robin, so a module never meets the stale participants that a kill -9 in an earlier module
left behind), DDS discovery stays on localhost, the test process sets up the middleware as
the suite's nodes do (clutch_common.middleware; at the end, what killed
processes left in /dev/shm removed), and every process a test starts is killed with its
process group.

Two tiers: a test that starts DDS (rclpy.init, a node's process, a process that starts
one) carries the `ros` marker (pytestmark for a whole module); `pytest -m "not ros"` is the
pure tier (`make test` runs its `slow` tests, which take seconds each, with the ros ones).
The tier is enforced: a test without the marker that starts DDS in this process, or starts
a node with the `processes` fixture, fails naming the marker, and the processes it starts
otherwise see a ROS_DOMAIN_ID that no rcl accepts (rclpy.init fails).
"""
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import settings

from clutch_common.child_process import executable_path, signal_group, start_in_group

# Property tests draw the same examples every run (a seed derived from the test), keep no
# example database between runs, and so pass or fail the same way on every machine.
settings.register_profile('clutch-hil', derandomize=True, database=None)
settings.load_profile('clutch-hil')

REPO = Path(__file__).resolve().parents[1]
PLUGIN_NAME = 'clutch-hil-harness'


def register(config):
    """Make this module a plugin of the pytest session (the pytest_configure of every test
    directory's conftest.py calls it; the first call registers, later ones find it)."""
    if config.pluginmanager.get_plugin(PLUGIN_NAME) is None:
        config.pluginmanager.register(sys.modules[__name__], PLUGIN_NAME)

_DOMAIN_LOCK_DIR = Path(tempfile.gettempdir())
_next_domain_offset = os.getpid() % 101


def _claim_domain_id():
    """(domain id in 1..101 that no other test run on this machine holds, its lock file).

    The search starts after the last id claimed, so ids are not reused before a wrap."""
    global _next_domain_offset
    for step in range(101):
        offset = (_next_domain_offset + step) % 101
        domain = 1 + offset
        f = open(_DOMAIN_LOCK_DIR / f'clutch-hil-ros-domain-{domain}.lock', 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.close()
            continue
        _next_domain_offset = offset + 1
        return domain, f
    raise RuntimeError('no free ROS_DOMAIN_ID in 1..101 on this machine')


def pytest_configure(config):
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    # the test's own nodes and every process it starts set up DDS as the suite's nodes do
    from clutch_common import middleware
    middleware.prepare()


def pytest_unconfigure(config):
    """What the processes killed by the tests left in /dev/shm goes (the nodes remove it at
    their start and exit; the last ones killed have no successor)."""
    from clutch_common import middleware
    middleware.remove_stale(exiting=True)


# -- the pure tier starts no DDS ---------------------------------------------------------

#: ROS_DOMAIN_ID of a test without the `ros` marker while it runs: not a number, so rcl
#: refuses it and a process the test starts fails at rclpy.init instead of joining DDS
NO_DDS_DOMAIN_ID = 'none-this-test-lacks-the-ros-marker'
_pure_test = None           # node id of the running test without the `ros` marker, if any
_module_domain = None       # the running module's ROS_DOMAIN_ID (fixture ros_domain)
_SESSION_DOMAIN_ID = os.environ.get('ROS_DOMAIN_ID')    # restored after each module


def _refuse_dds(what):
    if _pure_test is not None:
        pytest.fail(f'{_pure_test} {what} but has no `ros` marker: add @pytest.mark.ros '
                    '(or pytestmark = pytest.mark.ros for a whole module)', pytrace=False)


def _guard_rclpy_init():
    """rclpy's context init refuses to start DDS while a pure test runs."""
    from rclpy.context import Context
    if getattr(Context.init, 'pure_tier_guard', False):
        return
    original = Context.init

    def init(self, *args, **kwargs):
        _refuse_dds('starts DDS (rclpy.init)')
        return original(self, *args, **kwargs)
    init.pure_tier_guard = True
    Context.init = init


def _set_domain_env():
    """ROS_DOMAIN_ID for the running test: the module's domain, or none for a pure test."""
    if _pure_test is not None:
        os.environ['ROS_DOMAIN_ID'] = NO_DDS_DOMAIN_ID
    elif _module_domain is not None:
        os.environ['ROS_DOMAIN_ID'] = str(_module_domain)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    global _pure_test
    _pure_test = None if item.get_closest_marker('ros') else item.nodeid
    if _pure_test is not None:
        _guard_rclpy_init()
    _set_domain_env()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    _set_domain_env()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item):
    global _pure_test
    yield
    _pure_test = None


@pytest.fixture(scope='module', autouse=True)
def ros_domain():
    """A DDS domain of the module's own (set before any fixture of the module starts ROS)."""
    global _module_domain
    domain, lock = _claim_domain_id()
    _module_domain = domain
    _set_domain_env()
    yield domain
    _module_domain = None
    if _SESSION_DOMAIN_ID is None:
        os.environ.pop('ROS_DOMAIN_ID', None)
    else:
        os.environ['ROS_DOMAIN_ID'] = _SESSION_DOMAIN_ID
    lock.close()        # releases the flock


JS_DIR = REPO / 'tests' / 'interop_js'
JS_SETUP_HINT = 'run scripts/setup.sh (it installs the pinned npm packages of tests/interop_js)'


def js_command(script):
    """[node, tests/interop_js/script]: Foxglove's JavaScript libraries; fails (never
    skips) when Node.js >= 20 or the npm packages are missing."""
    import shutil
    node_exe = shutil.which('node')
    if node_exe is None:
        pytest.fail(f'node (Node.js >= 20) is not on PATH: install it and {JS_SETUP_HINT}')
    version = subprocess.run([node_exe, '--version'], capture_output=True, text=True).stdout
    if int(version.lstrip('v').split('.')[0] or 0) < 20:
        pytest.fail(f'node {version.strip()} is too old: install Node.js >= 20 and {JS_SETUP_HINT}')
    if not (JS_DIR / 'node_modules' / '.package-lock.json').is_file():
        pytest.fail(f'{JS_DIR.relative_to(REPO)}/node_modules is missing: {JS_SETUP_HINT}')
    return [node_exe, str(JS_DIR / script)]


def executable(package, name):
    """Path of an installed executable, resolved the way `ros2 run` resolves it."""
    return executable_path(package, name)


class ProcessGroup:
    """Processes started by one test; each in its own process group, all killed at the end."""

    def __init__(self, log_dir):
        self.log_dir = Path(log_dir)
        self.procs = []

    def start(self, package, name, *args, env=None):
        """Start an installed node executable (a test doing so needs the `ros` marker)."""
        _refuse_dds(f'starts the node {package}/{name}')
        return self.spawn(name, [executable(package, name), *args], env=env)

    def spawn(self, name, argv, env=None):
        """Start any command (logged as name) in a process group of its own."""
        # append mode: the child shares this file's offset, and output() seeks to 0 to read;
        # without O_APPEND the child's next line would overwrite the log's beginning
        log = open(self.log_dir / f'{name}-{len(self.procs)}.log', 'a+')
        # a hung process dumps every thread's Python stack on SIGABRT (see interrupt)
        proc = start_in_group(argv, log, env={**os.environ, 'PYTHONFAULTHANDLER': '1', **(env or {})},
                              orphan_signal=False)
        proc.log = log
        self.procs.append(proc)
        return proc

    @staticmethod
    def output(proc):
        proc.log.flush()
        proc.log.seek(0)
        return proc.log.read()

    def wait_for_output(self, proc, text, timeout_s=60.0):
        """Wait until proc's output holds text (AssertionError with the output if it exits
        first or the text never comes)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if text in self.output(proc):
                return
            assert proc.poll() is None, f'exited {proc.returncode} before {text!r}:\n{self.output(proc)}'
            time.sleep(0.05)
        raise AssertionError(f'{text!r} never came:\n{self.output(proc)}')

    @staticmethod
    def interrupt(proc, timeout=10.0):
        """Ctrl-C the process group and wait; return the exit code (None if it hung: then
        its and its children's Python stacks are dumped into their outputs by SIGABRT, for
        the report)."""
        if proc.poll() is None:
            signal_group(proc, signal.SIGINT)
        try:
            return proc.wait(timeout)
        except subprocess.TimeoutExpired:
            # its children first (a launcher's nodes run in sessions of their own)
            import psutil
            try:
                children = psutil.Process(proc.pid).children(recursive=True)
            except psutil.Error:
                children = []
            for child in children + [proc]:
                try:
                    child.send_signal(signal.SIGABRT)
                except (psutil.Error, ProcessLookupError):
                    pass
            try:
                proc.wait(5.0)
            except subprocess.TimeoutExpired:
                pass
            return None

    def close(self):
        for proc in self.procs:
            if proc.poll() is None:
                signal_group(proc, signal.SIGINT)
        deadline = time.monotonic() + 5.0
        for proc in self.procs:
            try:
                proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            signal_group(proc, signal.SIGKILL)
            proc.wait()
            proc.log.close()


@pytest.fixture
def processes(tmp_path):
    group = ProcessGroup(tmp_path)
    yield group
    group.close()
