"""The DDS middleware of a process of the suite, set up before rclpy.init (no rclpy here).

rmw_fastrtps_cpp (Fast DDS 2.14, the PyPI and Jazzy default) carries the data of processes
on one machine over shared memory: each reader listens on a port, a segment in /dev/shm
named after its port number, that every writer to it opens by name and keeps open
(SharedMemTransport::find_port). A participant restarted after kill -9 takes the dead one's
port numbers, and a writer that opens a port judges the port's listeners by their activity
within healthy_check_timeout_ms (1 s) and replaces the segment of a port that fails
(SharedMemGlobal::open_port_internal) - a listener that got no CPU for that long fails. With
shared memory a node restarted beside two CPU-bound processes sometimes stayed matched and
deaf, or was never heard (measured: benchmarks/bench_restart.py, README Reliability;
upstream reports of the same symptom: eProsima/Fast-DDS #5053, #2811, #5469); which of these
paths loses the reader was not pinned down. Under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
rmw_fastrtps 8.4.3 adds the shared-memory transport itself (with its default settings), so a
profile cannot remove the transport, only keep it unused.

So every process of the suite (`prepare`):
- announces only UDPv4 locators for its user data, the participant's default unicast
  locators of FAST_DDS_PROFILE (FASTRTPS_DEFAULT_PROFILES_FILE, unless the environment
  names a profile of its own): every other participant sends to it over UDP, which a
  process restarted on the same port receives at once and no other process can take away.
  Discovery is UDP already; loopback UDP costs more CPU per message than shared memory
  (Performance in the README);
- removes what processes that died left in /dev/shm (`remove_stale`): Fast DDS's own
  segments and ports whose lock files no live process holds (what `fastdds shm clean`
  removes), ports without a lock file and port mutexes that no live process has mapped,
  and Python's multiprocessing semaphores that no live process has mapped. Killed processes
  leave them (about 900 files after a run of the tests); Fast DDS takes a dead one's port
  over at the next start but never removes the rest.
"""
import fcntl
import os
import re
from pathlib import Path

SHM_DIR = Path('/dev/shm')
#: the profile of every process of the suite: user data over UDPv4 only (module doc)
FAST_DDS_PROFILE = Path(__file__).with_name('fastdds_user_data_over_udp.xml')
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')

_OWNER = re.compile(r'fastrtps_(?:[0-9a-f]{16}|port\d+)$')       # a segment or a port
_LOCK = re.compile(r'(fastrtps_(?:[0-9a-f]{16}|port\d+))_[es]l$')
_PORT_MUTEX = re.compile(r'sem\.(fastrtps_port\d+)_mutex$')
_PYTHON_SEMAPHORE = re.compile(r'sem\.mp-[\w-]+$')


def prepare(environ=os.environ):
    """Set up the middleware of this process (module doc) and remove the Fast DDS files whose
    locks no process holds (the quick part of remove_stale: start-up time matters); call
    before rclpy.init. Returns the names of the files removed."""
    if (environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') == 'rmw_fastrtps_cpp'
            and not any(environ.get(name) for name in PROFILE_VARIABLES)):
        environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(FAST_DDS_PROFILE)
    return remove_stale(unmapped=False)


def _is_locked(path):
    """True when a live process holds an flock on path (as Fast DDS's lock files are held)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)          # closing releases a lock taken here
    return False


def _mapped_names(shm_dir):
    """Names of the files of shm_dir that some process has mapped (/proc/*/maps)."""
    prefix = f'{shm_dir}/'
    mapped = set()
    for entry in os.scandir('/proc'):
        if not entry.name.isdigit():
            continue
        try:
            with open(f'/proc/{entry.name}/maps') as maps:
                for line in maps:
                    at = line.find(prefix)
                    if at >= 0:
                        mapped.add(line[at + len(prefix):].split(' (deleted)')[0].rstrip('\n'))
        except OSError:            # gone meanwhile, or not ours to read
            continue
    return mapped


def stale_files(shm_dir=SHM_DIR, unmapped=True):
    """The files of shm_dir that processes which died left (module doc), owned by this user:
    a Fast DDS segment or port with its lock files when none of them is held (Fast DDS holds
    them while it lives), with its port mutex; and (unmapped, which reads every process's
    /proc/<pid>/maps: about 0.2 s) when no process has them mapped, a segment or port without
    lock files, a port mutex without its port, a Python multiprocessing semaphore."""
    try:
        names = {entry.name for entry in os.scandir(shm_dir)
                 if entry.is_file(follow_symlinks=False) and entry.stat().st_uid == os.getuid()}
    except OSError:
        return []
    locks = {}                     # segment or port -> its lock files
    for name in names:
        if (match := _LOCK.match(name)):
            locks.setdefault(match.group(1), []).append(name)
    stale = set()
    for owner, owner_locks in locks.items():
        if not any(_is_locked(shm_dir / lock) for lock in owner_locks):
            stale.update(owner_locks)
            stale.update(name for name in (owner, f'sem.{owner}_mutex') if name in names)
    unguarded = [name for name in names - stale
                 if (_OWNER.match(name) and name not in locks) or _PYTHON_SEMAPHORE.match(name)
                 or ((match := _PORT_MUTEX.match(name)) and match.group(1) not in names)]
    if unmapped and unguarded:
        mapped = _mapped_names(shm_dir)
        for name in unguarded:
            if name not in mapped:
                stale.add(name)
                if f'sem.{name}_mutex' in names and f'sem.{name}_mutex' not in mapped:
                    stale.add(f'sem.{name}_mutex')
    return sorted(stale)


def remove_stale(shm_dir=SHM_DIR, unmapped=True):
    """Remove the stale files of shm_dir (stale_files); returns their names."""
    removed = []
    for name in stale_files(shm_dir, unmapped):
        try:
            os.unlink(shm_dir / name)
            removed.append(name)
        except OSError:            # removed by another process meanwhile
            pass
    return removed
