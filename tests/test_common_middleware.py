"""The middleware set-up of every process of the suite (clutch_common.middleware): the Fast
DDS profile of CLUTCH_USER_DATA_TRANSPORT=udp (user data over UDPv4, never a shared-memory
port) and the removal of what dead processes left in /dev/shm, judged on a directory of the test's own (locks held by a file
descriptor of this process or a child, mappings by mmap) and, for the profile, on a child
process's own mappings."""
import fcntl
import mmap
import os
import subprocess
import sys
import textwrap

import pytest

from clutch_common import middleware

SEGMENT = 'fastrtps_0123456789abcdef'


def touch(directory, *names):
    for name in names:
        (directory / name).write_bytes(b'\0' * 4096)


def hold(path, operation=fcntl.LOCK_EX):
    """An flock on path, as Fast DDS holds its lock files while it lives (close the fd to drop it)."""
    fd = os.open(path, os.O_RDONLY)
    fcntl.flock(fd, operation | fcntl.LOCK_NB)
    return fd


def test_prepare_names_the_udp_profile_only_when_asked_and_the_user_chose_none(tmp_path):
    environ = {}
    middleware.prepare(environ)
    assert environ == {}                               # the default: rmw_fastrtps's own set-up
    environ = {'CLUTCH_USER_DATA_TRANSPORT': 'udp'}
    middleware.prepare(environ)
    assert environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(middleware.FAST_DDS_PROFILE)
    assert middleware.FAST_DDS_PROFILE.is_file()
    own = {'CLUTCH_USER_DATA_TRANSPORT': 'udp', 'FASTDDS_DEFAULT_PROFILES_FILE': '/etc/my_profile.xml'}
    middleware.prepare(own)
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in own
    cyclone = {'CLUTCH_USER_DATA_TRANSPORT': 'udp', 'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}
    middleware.prepare(cyclone)
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in cyclone


def test_files_whose_locks_no_process_holds_are_stale_with_their_port_mutex(tmp_path):
    touch(tmp_path, SEGMENT, f'{SEGMENT}_el',                                  # dead segment
          'fastrtps_port7411', 'fastrtps_port7411_el', 'sem.fastrtps_port7411_mutex',   # dead port
          'fastrtps_fedcba9876543210', 'fastrtps_fedcba9876543210_el',          # live segment
          'fastrtps_port7413', 'fastrtps_port7413_sl', 'sem.fastrtps_port7413_mutex',   # live port
          'unrelated_file')
    live = [hold(tmp_path / 'fastrtps_fedcba9876543210_el'),
            hold(tmp_path / 'fastrtps_port7413_sl', fcntl.LOCK_SH)]
    try:
        assert middleware.stale_files(tmp_path, unmapped=False) == sorted([
            SEGMENT, f'{SEGMENT}_el', 'fastrtps_port7411', 'fastrtps_port7411_el',
            'sem.fastrtps_port7411_mutex'])
        removed = middleware.remove_stale(tmp_path, unmapped=False)
        assert len(removed) == 5
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted([
            'fastrtps_fedcba9876543210', 'fastrtps_fedcba9876543210_el', 'fastrtps_port7413',
            'fastrtps_port7413_sl', 'sem.fastrtps_port7413_mutex', 'unrelated_file'])
    finally:
        for fd in live:
            os.close(fd)
    # the owner died (its lock released): now they are stale too
    assert 'fastrtps_port7413' in middleware.stale_files(tmp_path, unmapped=False)


def test_files_without_locks_are_stale_only_when_no_process_maps_them(tmp_path):
    touch(tmp_path, 'fastrtps_port7415', 'sem.fastrtps_port7415_mutex',        # a port without lock
          'sem.fastrtps_port7417_mutex',                                        # a mutex without port
          'sem.mp-abc123', 'sem.mp-def456')                                      # Python semaphores
    with open(tmp_path / 'sem.mp-def456', 'r+b') as mapped_file:
        mapping = mmap.mmap(mapped_file.fileno(), 4096)          # a live process uses it
        try:
            assert middleware.stale_files(tmp_path, unmapped=False) == []        # the quick pass
            assert middleware.stale_files(tmp_path) == sorted([
                'fastrtps_port7415', 'sem.fastrtps_port7415_mutex', 'sem.fastrtps_port7417_mutex',
                'sem.mp-abc123'])
        finally:
            mapping.close()



def test_a_live_python_semaphore_is_never_stale():
    """glibc's sem_open maps a temporary file and links it to the semaphore's name, so a
    semaphore that only its creator holds (a dask worker's, before its child opened it) is
    mapped under no process's name for it: the scan goes by inode."""
    import multiprocessing
    lock = multiprocessing.get_context('spawn').Lock()     # a named semaphore in /dev/shm
    name = 'sem.' + lock._semlock.name.lstrip('/')
    assert (middleware.SHM_DIR / name).exists()
    assert name not in middleware.stale_files()


CHILD = textwrap.dedent('''
    import os, time
    from clutch_common import middleware
    middleware.prepare()
    import rclpy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node('middleware_probe')
    node.create_subscription(String, 'probe', lambda msg: None, 10)
    node.create_publisher(String, 'probe', 10)
    time.sleep(1.0)
    with open('/proc/self/maps') as maps:
        ports = sorted({line.split('/dev/shm/')[1].strip() for line in maps
                        if '/dev/shm/fastrtps_port' in line})
    print('PORTS', ports)
    node.destroy_node()
    rclpy.shutdown()
''')


@pytest.mark.ros
@pytest.mark.parametrize('profile', ['udp', 'default'])
def test_with_user_data_over_udp_a_process_listens_on_no_shared_memory_port(tmp_path, profile):
    """CLUTCH_USER_DATA_TRANSPORT=udp: a participant's user data listens on UDP only, the
    process maps no shared-memory port of its own (by default, the control, it maps one)."""
    env = dict(os.environ)
    for name in middleware.PROFILE_VARIABLES:
        env.pop(name, None)
    env[middleware.TRANSPORT_VARIABLE] = 'udp' if profile == 'udp' else ''
    result = subprocess.run([sys.executable, '-c', CHILD], env=env, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    ports = next(line for line in result.stdout.splitlines() if line.startswith('PORTS'))
    if profile == 'default':
        assert 'fastrtps_port' in ports, result.stdout
    else:
        assert ports == 'PORTS []', result.stdout
