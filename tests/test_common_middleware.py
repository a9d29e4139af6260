"""The middleware set-up of every process of the suite (clutch_common.middleware): its Fast
DDS profile at work (a listener stopped for seconds keeps its port; with
CLUTCH_USER_DATA_TRANSPORT=udp user data never uses a shared-memory port) and the removal
of what dead processes left in /dev/shm, judged on a directory of the test's own (locks
held by a file descriptor of this process or a child, mappings by mmap) and, for the
profile, on a child process's own mappings."""
import fcntl
import mmap
import os
import subprocess
import sys
import textwrap
import time

import pytest

from clutch_common import fast_dds_profile, middleware

SEGMENT = 'fastrtps_0123456789abcdef'


def touch(directory, *names):
    for name in names:
        (directory / name).write_bytes(b'\0' * 4096)


def hold(path, operation=fcntl.LOCK_EX):
    """An flock on path, as Fast DDS holds its lock files while it lives (close the fd to drop it)."""
    fd = os.open(path, os.O_RDONLY)
    fcntl.flock(fd, operation | fcntl.LOCK_NB)
    return fd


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



def test_a_dead_readers_port_that_a_live_writer_maps_is_held_not_taken_over(tmp_path):
    """A restarted participant took the dead one's port number (its lock file not held) and
    listened on a new segment of that name while live writers pushed into the old one: the
    restarted node heard nothing. Such a port now stays until nobody maps it, and the next
    process holds its lock, so that Fast DDS takes the port for busy."""
    dead = ['fastrtps_port7411', 'fastrtps_port7411_el', 'sem.fastrtps_port7411_mutex']
    forgotten = ['fastrtps_port7001', 'fastrtps_port7001_el']     # dead, mapped by nobody
    touch(tmp_path, *dead, *forgotten)
    with open(tmp_path / 'fastrtps_port7411', 'r+b') as segment:
        mapping = mmap.mmap(segment.fileno(), 4096)                  # a live writer's mapping
        try:
            stale, _, mapped_dead = middleware._scan(tmp_path, unmapped=False, exiting=False)
            assert stale == sorted(forgotten) and mapped_dead == ['fastrtps_port7411']
            assert middleware.hold_dead_ports(tmp_path, mapped_dead) == ['fastrtps_port7411']
            with pytest.raises(OSError):                             # as Fast DDS tries it
                hold(tmp_path / 'fastrtps_port7411_el')
            assert middleware.remove_stale(tmp_path, unmapped=False) == sorted(forgotten)
        finally:
            mapping.close()
    os.close(middleware._held_ports.pop('fastrtps_port7411'))        # this "process" ends
    assert middleware.stale_files(tmp_path, unmapped=False) == sorted(dead)   # unmapped now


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
    env[fast_dds_profile.TRANSPORT_VARIABLE] = 'udp' if profile == 'udp' else ''
    result = subprocess.run([sys.executable, '-c', CHILD], env=env, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    ports = next(line for line in result.stdout.splitlines() if line.startswith('PORTS'))
    if profile == 'default':
        assert 'fastrtps_port' in ports, result.stdout
    else:
        assert ports == 'PORTS []', result.stdout


PEER = textwrap.dedent('''
    import sys
    from clutch_common import middleware
    middleware.prepare()
    import rclpy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node(sys.argv[1])
    if sys.argv[1] == 'talker':
        publisher = node.create_publisher(String, 'restart_probe', 10)
        node.create_timer(0.01, lambda: publisher.publish(String(data='hello')))
    else:
        heard = []
        def callback(msg):
            if not heard:
                print('HEARD', flush=True)
            heard.append(msg)
        node.create_subscription(String, 'restart_probe', callback, 10)
    print('READY', flush=True)
    rclpy.spin(node)
''')


def shm_ports_mapped(pid):
    """{fastrtps_port<N>: inodes of the segments of that name that process pid maps}."""
    mapped = {}
    with open(f'/proc/{pid}/maps') as maps:
        for line in maps:
            if '/dev/shm/fastrtps_port' in line:
                fields = line.split()
                name = fields[5].split('/dev/shm/')[1]
                mapped.setdefault(name, set()).add(int(fields[4]))
    return mapped


@pytest.mark.ros
def test_a_restarted_listener_never_takes_a_port_a_live_writer_still_pushes_into(processes):
    """Issue 21: a node restarted after kill -9 took the dead one's shared-memory port numbers
    (its user data and its graph reader's) on new segments, while the live writers still
    pushed into the old ones, and heard nothing for a second or more (or, when the writer's
    watchdog never judged the dead listener, never). The writer is stopped (SIGSTOP: its
    watchdog cannot drop the old segment meanwhile); the restarted listener listens on no
    port name whose old segment the writer maps, and hears the writer once it goes on. (A
    process that removes dead ports' files meanwhile - `fastdds shm clean`, or this suite
    before this change - makes the port look new, and the test fail.)"""
    import signal

    def start(role):
        return processes.spawn(role, [sys.executable, '-c', PEER, role])

    talker = start('talker')
    first = start('listener')
    processes.wait_for_output(first, 'HEARD')
    os.kill(talker.pid, signal.SIGSTOP)
    try:
        first.kill()
        first.wait()
        second = start('listener')
        processes.wait_for_output(second, 'READY')
        talker_maps = shm_ports_mapped(talker.pid)
        old_segments = {name for name, inodes in shm_ports_mapped(second.pid).items()
                        if name in talker_maps and talker_maps[name] - inodes}
        assert not old_segments, f'{old_segments}: the talker pushes into old segments of these'
    finally:
        os.kill(talker.pid, signal.SIGCONT)
    processes.wait_for_output(second, 'HEARD', timeout_s=30.0)


#: a listener that says when it hears the talker again after a pause of more than 2 s
PAUSED_LISTENER = textwrap.dedent('''
    import time
    from clutch_common import middleware
    middleware.prepare()
    import rclpy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node('paused_listener')
    last = []
    def callback(msg):
        now = time.monotonic()
        if not last:
            print('HEARD', flush=True)
        elif now - last[0] > 2.0:
            print('AGAIN', flush=True)
        last[:] = [now]
    node.create_subscription(String, 'restart_probe', callback, 10)
    rclpy.spin(node)
''')


@pytest.mark.ros
def test_a_listener_stopped_for_seconds_keeps_its_port_and_hears_again(processes):
    """A node that gets no CPU for 2.5 s (SIGSTOP here; Ctrl-Z or a starved machine in a
    rig) under a 100 Hz talker: with the suite's Fast DDS profile (a 3 s shared-memory
    watchdog) the talker still pushes into the very segment the listener listens on, and the
    listener hears it again. With rmw_fastrtps's own LOCALHOST set-up (a 1 s watchdog) the
    talker takes the listener for dead and moves to a new segment of the port's name (3 of 4
    runs with a 5 s stop), the start of the race that left a recorder deaf to the thermal
    node for good (clutch_common.fast_dds_profile)."""
    import signal
    talker = processes.spawn('talker', [sys.executable, '-c', PEER, 'talker'])
    listener = processes.spawn('listener', [sys.executable, '-c', PAUSED_LISTENER])
    processes.wait_for_output(listener, 'HEARD')
    before = shm_ports_mapped(listener.pid)
    os.kill(listener.pid, signal.SIGSTOP)
    try:
        time.sleep(2.5)
        talker_maps = shm_ports_mapped(talker.pid)
    finally:
        os.kill(listener.pid, signal.SIGCONT)
    moved = {name for name, inodes in talker_maps.items()
             if name in before and inodes - before[name]}
    assert not moved, f'{moved}: the talker pushes into new segments of these'
    processes.wait_for_output(listener, 'AGAIN', timeout_s=10.0)
