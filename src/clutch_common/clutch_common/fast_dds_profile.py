"""The Fast DDS profile of a process of the suite, chosen from its environment before
rclpy.init (no rclpy here; clutch_common.middleware.prepare applies it).

Why there is one. Fast DDS 2.14's shared-memory transport watches the listener of every
port a process has open (SharedMemGlobal::Port::WatchTask): a listener that shows no sign
of life for healthy_check_timeout_ms (1 s by default) is taken for dead and its port is
marked broken. A process that gets no CPU for longer than that - stopped with Ctrl-Z or
SIGSTOP, starved on a loaded machine - is not dead, and what follows can leave it deaf for
good: every writer that pushes to it meanwhile drops the port and opens a new segment of
the same name (nobody listens there); when the listener runs again it resets that segment
and listens on a fresh one; then a writer drops its new segment, and the last reference to
a port removes the segment *by name* (SharedMemGlobal::Port::~Port), which is now the
listener's live one. Writers that still map it go on delivering; every writer that opens
the port again gets another segment nobody listens on. Seen in the tests: a recorder
stopped for 5 s while the suite ran, then the thermal node stopped for 5 s, recorded none
of the thermal node's messages after the stop in 8 of 19 runs (its own segment unlinked,
the thermal node mapping another one of the name: /proc/<pid>/maps, /proc/locks). The
window closes only where the watchdog does not fire, so the suite gives its shared-memory
transport a watchdog of SHM_HEALTHY_CHECK_TIMEOUT_MS: a node stopped or starved for less
than that is never taken for dead (a writer's push to its full port is dropped, and the
reliable protocol repairs it when it runs again). A process killed outright is not helped
by the watchdog either way: clutch_common.middleware holds its ports.

Why 3 s and not more. The same timeout sets how long a writer may wait when it opens an
existing port: Fast DDS checks the port's listeners first, and a listener idle since the
watchdog's last pass shows life only at its next wake-up, every third of the timeout
(SharedMemGlobal::Port::healthy_check). So the first send of a restarted node to a node
that has been idle meanwhile waits up to a third of the timeout: 0.33 s with 1 s, 1 s here.
With 10 s (3.3 s) the restart benchmark heard a restarted dynamics node within 5 s in 5
and 6 of 10 restarts instead of 9 and 10 (two A/B pairs, both nodes, two CPU hogs).

What it changes. rmw_fastrtps sets the transports itself under
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (shared memory with the default watchdog, UDPv4
with 32 initial peers, no multicast, 127.0.0.1 as the initial peer) and a profile cannot
change them. So when the range is LOCALHOST, no ROS_STATIC_PEERS are named and the
environment names no Fast DDS profile of its own, a process of the suite asks rmw for
SYSTEM_DEFAULT (Fast DDS's own set-up) and names a profile that is that same localhost
set-up with the longer watchdog: other ROS processes on the machine with plain LOCALHOST
discover it and share memory with it as before. With CLUTCH_USER_DATA_TRANSPORT=udp the
profile also announces the participant's user data on UDPv4 only (no shared-memory port for
it; clutch_common.middleware tells why that is not the default). A child process inherits
both and runs the same set-up; a process of the suite first undoes what its parent's
profile replaced (the markers below), so a child started with another discovery range or
its own profile gets that.
"""
import hashlib
import os
import tempfile
from pathlib import Path

PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
TRANSPORT_VARIABLE = 'CLUTCH_USER_DATA_TRANSPORT'
RANGE_VARIABLE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
#: markers of what this module replaced: the profile file it named, the range it replaced
OWN_PROFILE_VARIABLE = 'CLUTCH_FAST_DDS_PROFILE'
REPLACED_RANGE_VARIABLE = 'CLUTCH_REPLACED_DISCOVERY_RANGE'
#: the shared-memory watchdog of the localhost profile (module doc); Fast DDS's default 1000
SHM_HEALTHY_CHECK_TIMEOUT_MS = 3_000
#: the longest a writer's first send to a port may wait for the port's idle listeners to
#: show life, a third of the watchdog (SharedMemGlobal::Port::healthy_check) [s]
SHM_FIRST_SEND_WAIT_S = SHM_HEALTHY_CHECK_TIMEOUT_MS / 3 / 1000
#: rmw_fastrtps's number of localhost participants to announce to under LOCALHOST
INITIAL_PEERS_RANGE = 32

_LOCALHOST_TRANSPORTS = f'''\
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>clutch_hil_shm</transport_id>
        <type>SHM</type>
        <healthy_check_timeout_ms>{SHM_HEALTHY_CHECK_TIMEOUT_MS}</healthy_check_timeout_ms>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>clutch_hil_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>{INITIAL_PEERS_RANGE}</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
'''
_LOCALHOST_RTPS = '''\
        <userTransports>
          <transport_id>clutch_hil_shm</transport_id>
          <transport_id>clutch_hil_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4/></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
'''
_USER_DATA_OVER_UDP_RTPS = '''\
        <defaultUnicastLocatorList>
          <locator><udpv4/></locator>
        </defaultUnicastLocatorList>
'''


def profile_text(localhost, user_data_over_udp):
    """The Fast DDS XML profile (module doc): rmw_fastrtps's localhost set-up with the longer
    shared-memory watchdog, user data announced on UDPv4 only, or both."""
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<!-- clutch-hil: written by clutch_common.fast_dds_profile -->\n'
            '<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">\n'
            '  <profiles>\n'
            + (_LOCALHOST_TRANSPORTS if localhost else '')
            + '    <participant profile_name="clutch_hil" is_default_profile="true">\n'
              '      <rtps>\n'
            + (_LOCALHOST_RTPS if localhost else '')
            + (_USER_DATA_OVER_UDP_RTPS if user_data_over_udp else '')
            + '      </rtps>\n'
              '    </participant>\n'
              '  </profiles>\n'
              '</dds>\n')


def profile_file(text, directory=None):
    """A file holding text, named by its content in the temporary directory (written once,
    atomically, so that processes starting together never read half of it)."""
    directory = Path(directory or tempfile.gettempdir())
    path = directory / f'clutch-hil-fastdds-{hashlib.sha256(text.encode()).hexdigest()[:16]}.xml'
    if not path.is_file() or path.read_text() != text:
        partial = path.with_name(f'{path.name}.{os.getpid()}.partial')
        partial.write_text(text)
        partial.replace(path)
    return path


def undo_inherited(environ):
    """Take back what a parent process's profile replaced (module doc), so that this
    process decides from its own environment."""
    own = environ.pop(OWN_PROFILE_VARIABLE, None)
    replaced = environ.pop(REPLACED_RANGE_VARIABLE, None)
    if own and environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') == own:
        del environ['FASTRTPS_DEFAULT_PROFILES_FILE']
    if replaced and environ.get(RANGE_VARIABLE) == 'SYSTEM_DEFAULT':
        environ[RANGE_VARIABLE] = replaced


def apply(environ, directory=None):
    """Name the profile of this process in environ (module doc), when it uses rmw_fastrtps
    and names no profile of its own. Returns the profile file, or None."""
    undo_inherited(environ)
    if (environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') != 'rmw_fastrtps_cpp'
            or any(environ.get(name) for name in PROFILE_VARIABLES)):
        return None
    localhost = environ.get(RANGE_VARIABLE) == 'LOCALHOST' and not environ.get('ROS_STATIC_PEERS')
    user_data_over_udp = environ.get(TRANSPORT_VARIABLE, '') == 'udp'
    if not (localhost or user_data_over_udp):
        return None
    path = str(profile_file(profile_text(localhost, user_data_over_udp), directory))
    environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = environ[OWN_PROFILE_VARIABLE] = path
    if localhost:
        environ[RANGE_VARIABLE] = 'SYSTEM_DEFAULT'
        environ[REPLACED_RANGE_VARIABLE] = 'LOCALHOST'
    return path
