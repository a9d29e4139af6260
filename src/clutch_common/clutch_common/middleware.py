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

User data over UDP instead (CLUTCH_USER_DATA_TRANSPORT=udp, or FAST_DDS_PROFILE named in
FASTRTPS_DEFAULT_PROFILES_FILE by hand) took the deafness away in the restart benchmark,
but it is not the default: the realtime kill -9 test failed 3 of 3 runs with it (the
surviving dynamics node's clamp_load arriving more than stale_timeout_s late, a restarted
node's data not within 30 s) and passed with shared memory. The cause was not pinned down;
a candidate: loopback UDP drops datagrams when a receiving process gets no CPU for a moment
and its socket buffer (the OS default, 208 KiB; rmw_fastrtps's own UDP transport under
LOCALHOST takes no size from a profile) overflows, and the reliable repair holds back every
later sample of that writer.

So every process of the suite (`prepare`):
- carries its user data as rmw_fastrtps sets it up (shared memory on one machine), unless
  CLUTCH_USER_DATA_TRANSPORT=udp and the environment names no Fast DDS profile of its own:
  then the participant's default unicast locators of FAST_DDS_PROFILE are UDPv4 only and
  every other participant sends to it over UDP;
- removes what processes that died left in /dev/shm (`remove_stale`): Fast DDS's own
  segments and ports whose lock files no live process holds (what `fastdds shm clean`
  removes), ports without a lock file and port mutexes that no live process has mapped,
  and Python's multiprocessing semaphores that no live process has mapped (by inode: glibc's
  sem_open maps a temporary file and links it to the semaphore's name, so a live
  semaphore's name can be in no process's maps). Killed processes
  leave them (about 900 files after a run of the tests); Fast DDS takes a dead one's port
  over at the next start but never removes the rest.
"""
import fcntl
import os
import re
from pathlib import Path

SHM_DIR = Path('/dev/shm')
#: the Fast DDS profile of CLUTCH_USER_DATA_TRANSPORT=udp: user data over UDPv4 only (module doc)
FAST_DDS_PROFILE = Path(__file__).with_name('fastdds_user_data_over_udp.xml')
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
TRANSPORT_VARIABLE = 'CLUTCH_USER_DATA_TRANSPORT'

_OWNER = re.compile(r'fastrtps_(?:[0-9a-f]{16}|port\d+)$')       # a segment or a port
_LOCK = re.compile(r'(fastrtps_(?:[0-9a-f]{16}|port\d+))_[es]l$')
_PORT_MUTEX = re.compile(r'sem\.(fastrtps_port\d+)_mutex$')
_PYTHON_SEMAPHORE = re.compile(r'sem\.mp-[\w-]+$')


def prepare(environ=os.environ):
    """Set up the middleware of this process (module doc) and remove the Fast DDS files whose
    locks no process holds (the quick part of remove_stale: start-up time matters); call
    before rclpy.init. Returns the names of the files removed."""
    if (environ.get(TRANSPORT_VARIABLE, '') == 'udp'
            and environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') == 'rmw_fastrtps_cpp'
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


def _mapped_inodes(shm_dir, exclude_pid=None):
    """{inode: pids} of the files of shm_dir that some process (but exclude_pid) has mapped
    (/proc/*/maps; by inode, whatever name the file had when it was mapped)."""
    prefix = f' {shm_dir}/'
    mapped = {}
    for entry in os.scandir('/proc'):
        if not entry.name.isdigit() or entry.name == str(exclude_pid):
            continue
        try:
            with open(f'/proc/{entry.name}/maps') as maps:
                for line in maps:
                    if prefix in line:      # address perms offset device inode path
                        mapped.setdefault(int(line.split()[4]), set()).add(int(entry.name))
        except (OSError, ValueError, IndexError):      # gone meanwhile, or not ours to read
            continue
    return mapped


def stale_files(shm_dir=SHM_DIR, unmapped=True, exiting=False):
    """The stale files of shm_dir (_scan)."""
    return _scan(shm_dir, unmapped, exiting)[0]


def _scan(shm_dir, unmapped, exiting):
    """The files of shm_dir that processes which died left (module doc), owned by this user:
    a Fast DDS segment or port with its lock files when none of them is held (Fast DDS holds
    them while it lives), with its port mutex; and (unmapped, which reads every process's
    /proc/<pid>/maps: about 0.2 s) when no process has them mapped, a segment or port without
    lock files (a writer creates the port of a reader not there yet, and locks nothing), a
    port mutex without its port, a Python multiprocessing semaphore. exiting: this process's
    own mappings do not count (its participants are shut down; rmw_fastrtps unmaps them only
    when the process ends, and the last process of a run would keep them for good).
    Returns (sorted stale names, pids of the other processes that map a lock-less file)."""
    try:
        inodes = {entry.name: entry.inode() for entry in os.scandir(shm_dir)
                  if entry.is_file(follow_symlinks=False) and entry.stat().st_uid == os.getuid()}
    except OSError:
        return [], set()
    names = set(inodes)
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
    holders = set()
    if unmapped and unguarded:
        mapped = _mapped_inodes(shm_dir, os.getpid() if exiting else None)
        for name in unguarded:
            if inodes[name] not in mapped:
                stale.add(name)
                mutex = f'sem.{name}_mutex'
                if mutex in names and inodes[mutex] not in mapped:
                    stale.add(mutex)
            else:
                holders.update(mapped[inodes[name]])
    return sorted(stale), holders


def remove_stale(shm_dir=SHM_DIR, unmapped=True, exiting=False):
    """Remove the stale files of shm_dir (stale_files); returns their names. exiting: a
    detached cleaner also waits (at most CLEANER_WAIT_S) for this process and the others that
    still map a lock-less file (the other nodes of a run, exiting at the same time) to end,
    and looks again: rmw_fastrtps destroys the participant only when the process ends, and
    its writers' last messages to readers already gone create those readers' ports again
    (a writer opening a missing port creates it, without a lock), so the last process of a
    run leaves nothing behind."""
    stale, holders = _scan(shm_dir, unmapped, exiting)
    removed = []
    for name in stale:
        try:
            os.unlink(shm_dir / name)
            removed.append(name)
        except OSError:            # removed by another process meanwhile
            pass
    if exiting:
        holders.add(os.getpid())
        import subprocess
        import sys
        subprocess.Popen([sys.executable, __file__, str(shm_dir), *map(str, sorted(holders))],
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True, close_fds=True)
    return removed


CLEANER_WAIT_S = 30.0


def _clean_after(shm_dir, pids):
    """The detached cleaner of remove_stale: once pids ended (or CLEANER_WAIT_S passed), the
    stale files of shm_dir go."""
    import time
    deadline = time.monotonic() + CLEANER_WAIT_S
    while any(os.path.exists(f'/proc/{pid}') for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    remove_stale(Path(shm_dir))


if __name__ == '__main__':           # the cleaner, run by its file: no package import needed
    import sys
    _clean_after(sys.argv[1], [int(pid) for pid in sys.argv[2:]])
