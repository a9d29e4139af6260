"""The DDS middleware of a process of the suite, set up before rclpy.init (no rclpy here).

rmw_fastrtps_cpp (Fast DDS 2.14, the PyPI and Jazzy default) carries the data of processes
on one machine over shared memory: each reader listens on a port, a segment in /dev/shm
named after its port number (fastrtps_port<N>, with the lock file fastrtps_port<N>_el that
the listening process holds), that every writer to it opens by name once and keeps mapped
(SharedMemTransport::find_port). A participant takes the lowest port numbers that no live
process holds: its user data port from its participant ID, and the port of its graph reader
(ros_discovery_info, which rmw_fastrtps opens with unique network flows: the lowest free
port from 7000). After kill -9 and a restart those are the dead participant's. The restarted
one resets the dead segment (a "zombie": its lock file not held) and listens on a new
segment of the same name, while the live writers go on pushing into the old one until their
watchdog judges its listener dead (SharedMemGlobal::Port::WatchTask: a listener frozen for
healthy_check_timeout_ms, 1 s by default and 3 s in the suite's profile, or never, when it
died neither waiting nor processing). Meanwhile the restarted node hears nothing from them -
its graph lacks their node names, so a start gate waiting for a named node waits too -
measured in the restart benchmark as restarts heard 5 s late or never
(benchmarks/bench_restart.py; upstream reports of the same symptom: eProsima/Fast-DDS #5053,
#2811, #5469). So each process of the suite holds the lock of every dead reader's port that
a live process still maps (`prepare`, `hold_dead_ports`) for its life: Fast DDS takes the
port for busy and moves on to the next number, so no restarted participant listens where
live writers still push into a dead segment; once no process maps it, the port is removed as
stale. The same watchdog also takes a live process that got no CPU for a second for dead,
with worse consequences: the suite's Fast DDS profile lengthens it
(clutch_common.fast_dds_profile).

User data over UDP instead (CLUTCH_USER_DATA_TRANSPORT=udp) took the deafness away in the
restart benchmark, but it is not the default: the realtime kill -9 test failed 3 of 3 runs
with it (the surviving dynamics node's clamp_load arriving more than stale_timeout_s late, a
restarted node's data not within 30 s) and passed with shared memory. The cause was not
pinned down; a candidate: loopback UDP drops datagrams when a receiving process gets no CPU
for a moment and its socket buffer (the OS default, 208 KiB; rmw_fastrtps's own UDP
transport under LOCALHOST takes no size from a profile) overflows, and the reliable repair
holds back every later sample of that writer.

So every process of the suite (`prepare`):
- names its Fast DDS profile (clutch_common.fast_dds_profile): on localhost, rmw_fastrtps's
  set-up with a shared-memory watchdog that a stopped or starved process outlasts; with
  CLUTCH_USER_DATA_TRANSPORT=udp, user data over UDPv4 only;
- holds the lock files of dead readers' ports that live writers still map (above);
- removes what processes that died left in /dev/shm (`remove_stale`): Fast DDS's own
  segments and ports whose lock files no live process holds (what `fastdds shm clean`
  removes; a port once no live process maps it either), ports without a lock file and
  port mutexes that no live process has mapped, and Python's multiprocessing semaphores
  that no live process has mapped (by inode: glibc's sem_open maps a temporary file and
  links it to the semaphore's name, so a live semaphore's name can be in no process's
  maps). Killed processes leave them (about 900 files after a run of the tests); Fast DDS
  never removes them.
"""
import fcntl
import os
import re
from pathlib import Path

SHM_DIR = Path('/dev/shm')

_OWNER = re.compile(r'fastrtps_(?:[0-9a-f]{16}|port\d+)$')       # a segment or a port
_LOCK = re.compile(r'(fastrtps_(?:[0-9a-f]{16}|port\d+))_[es]l$')
_PORT_MUTEX = re.compile(r'sem\.(fastrtps_port\d+)_mutex$')
_PYTHON_SEMAPHORE = re.compile(r'sem\.mp-[\w-]+$')


def prepare(environ=os.environ):
    """Set up the middleware of this process (module doc): name its Fast DDS profile, remove
    the Fast DDS files whose locks no process holds (the quick part of remove_stale:
    start-up time matters) and hold the ports that dead readers left to live writers; call
    before rclpy.init. Returns the names of the files removed."""
    from clutch_common import fast_dds_profile     # here: the cleaner runs this file alone
    fast_dds_profile.apply(environ)
    stale, _, dead_ports = _scan(SHM_DIR, unmapped=False, exiting=False)
    hold_dead_ports(SHM_DIR, dead_ports)
    return _remove(SHM_DIR, stale)


#: the lock files of dead readers' ports this process holds (hold_dead_ports), open for its life
_held_ports = {}


def hold_dead_ports(shm_dir, ports):
    """Take the exclusive lock of each of ports (a dead reader's port that a live writer still
    maps, _scan) for the life of this process, so that its participant does not take the
    port over (module doc). Returns the ports held."""
    for port in ports:
        if port in _held_ports:
            continue
        try:
            fd = os.open(shm_dir / f'{port}_el', os.O_RDONLY)
        except OSError:        # no exclusive lock file (a shared port), or removed meanwhile
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:        # taken meanwhile (a participant, or another process's hold)
            os.close(fd)
            continue
        _held_ports[port] = fd
    return [port for port in ports if port in _held_ports]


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
    them while it lives), with its port mutex - a port only once no process maps it (a dead
    reader's port that a live writer maps stays, and is returned to be held); and (unmapped,
    or dead ports found: this reads every process's /proc/<pid>/maps, about 1 ms for 70
    processes here) when no process has them mapped, a segment or port without
    lock files (a writer creates the port of a reader not there yet, and locks nothing), a
    port mutex without its port, a Python multiprocessing semaphore. exiting: this process's
    own mappings do not count (its participants are shut down; rmw_fastrtps unmaps them only
    when the process ends, and the last process of a run would keep them for good).
    Returns (sorted stale names, pids of the other processes that map a lock-less file or a
    dead port, sorted dead ports that a live process maps)."""
    inodes = {}
    try:
        for entry in os.scandir(shm_dir):
            try:
                if entry.is_file(follow_symlinks=False) and entry.stat().st_uid == os.getuid():
                    inodes[entry.name] = entry.inode()
            except OSError:        # removed meanwhile (another process cleaning, a port closing)
                continue
    except OSError:
        return [], set(), []
    names = set(inodes)
    locks = {}                     # segment or port -> its lock files
    for name in names:
        if (match := _LOCK.match(name)):
            locks.setdefault(match.group(1), []).append(name)
    stale = set()

    def owner_stale(owner):        # a segment or port, its lock files and its port mutex
        stale.update(locks[owner])
        stale.update(name for name in (owner, f'sem.{owner}_mutex') if name in names)

    dead_ports = []                # a dead reader's port: stale once no live writer maps it
    for owner, owner_locks in locks.items():
        if not any(_is_locked(shm_dir / lock) for lock in owner_locks):
            if owner in names and owner.startswith('fastrtps_port'):
                dead_ports.append(owner)
            else:
                owner_stale(owner)
    unguarded = [name for name in names - stale
                 if (_OWNER.match(name) and name not in locks) or _PYTHON_SEMAPHORE.match(name)
                 or ((match := _PORT_MUTEX.match(name)) and match.group(1) not in names)]
    holders = set()
    mapped_dead_ports = []
    if dead_ports or (unmapped and unguarded):
        mapped = _mapped_inodes(shm_dir, os.getpid() if exiting else None)
        for port in dead_ports:
            if inodes[port] in mapped:     # kept whole, and held by the next process (prepare)
                mapped_dead_ports.append(port)
                holders.update(mapped[inodes[port]])
            else:
                owner_stale(port)
        for name in unguarded if unmapped else ():
            if inodes[name] not in mapped:
                stale.add(name)
                mutex = f'sem.{name}_mutex'
                if mutex in names and inodes[mutex] not in mapped:
                    stale.add(mutex)
            else:
                holders.update(mapped[inodes[name]])
    return sorted(stale), holders, sorted(mapped_dead_ports)


def _remove(shm_dir, names):
    removed = []
    for name in names:
        try:
            os.unlink(shm_dir / name)
            removed.append(name)
        except OSError:            # removed by another process meanwhile
            pass
    return removed


def remove_stale(shm_dir=SHM_DIR, unmapped=True, exiting=False):
    """Remove the stale files of shm_dir (stale_files); returns their names. exiting: a
    detached cleaner also waits (at most CLEANER_WAIT_S) for this process and the others that
    still map a lock-less file (the other nodes of a run, exiting at the same time) to end,
    and looks again: rmw_fastrtps destroys the participant only when the process ends, and
    its writers' last messages to readers already gone create those readers' ports again
    (a writer opening a missing port creates it, without a lock), so the last process of a
    run leaves nothing behind."""
    stale, holders, _ = _scan(shm_dir, unmapped, exiting)
    removed = _remove(shm_dir, stale)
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
