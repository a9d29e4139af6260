"""Real-time scheduling of a node's process (Linux): SCHED_FIFO and memory locking.

Asked for by default in realtime mode, the way ros2_control's controller manager asks for
its loop (DEFAULT_PRIORITY, the dynamics node's realtime_priority; 0 switches it off), and
never a requirement: without the permission (CAP_SYS_NICE / RLIMIT_RTPRIO, CAP_IPC_LOCK /
RLIMIT_MEMLOCK) the node says so in one WARN line and runs with the normal scheduler. The
priority is the node's own thread's (the spin loop that computes and publishes every
period; a publish hands the sample to the shared-memory transport in that thread), and is
inherited by threads it creates later; the middleware's threads, made with the node's
participant, keep the normal scheduler. They used to get SCHED_FIFO too: on two busy cores
their resends to readers that had fallen behind (a recorder or thermal node starved for a
moment, a `ros2 topic echo`) then took the CPU those very readers needed, and a thermal
node stopped for 2.5 s never caught up again: 1700-3900 of 8001 contacts never reached it
before the run ended (measured twice; with the node's thread alone at FIFO, or none, it
got all 8001 and the dynamics node kept real time). Memory locking (mlockall MCL_CURRENT |
MCL_FUTURE) keeps page faults out of the periods.
"""
import ctypes
import ctypes.util
import os

MCL_CURRENT, MCL_FUTURE = 1, 2
MAX_PRIORITY = 98          # leave 99 to the kernel's own watchdogs
DEFAULT_PRIORITY = 50      # ros2_control's controller manager default (thread_priority)


def set_fifo_priority(priority):
    """SCHED_FIFO at priority (1..MAX_PRIORITY) for the calling thread (module doc); returns
    '' or the reason it could not be done (one line)."""
    if not 1 <= priority <= MAX_PRIORITY:
        return f'realtime_priority must be within 1..{MAX_PRIORITY}, got {priority}'
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        return ('SCHED_FIFO refused by the OS (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO '
                f'of at least {priority}, e.g. limits.conf rtprio); running with the normal scheduler')
    except (OSError, AttributeError) as error:
        return f'SCHED_FIFO not available here ({error}); running with the normal scheduler'
    return ''


def lock_memory():
    """mlockall(MCL_CURRENT | MCL_FUTURE); returns '' or the reason it failed (one line)."""
    libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        errno = ctypes.get_errno()
        return (f'mlockall refused ({os.strerror(errno)}; needs CAP_IPC_LOCK or a large '
                'enough RLIMIT_MEMLOCK); memory not locked')
    return ''


def apply(priority, logger):
    """Switch real-time scheduling on for this process when priority > 0: FIFO priority and
    locked memory; what was refused in one WARN line. Returns True when both took effect."""
    if priority <= 0:
        return False
    problems = [problem for problem in (set_fifo_priority(priority), lock_memory()) if problem]
    if problems:
        logger.warn('; '.join(problems))
    else:
        logger.info(f'real-time scheduling: SCHED_FIFO priority {priority}, memory locked')
    return not problems
