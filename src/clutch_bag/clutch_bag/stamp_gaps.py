"""Messages missing from a topic whose header stamps lie on a fixed time grid.

The suite's periodic topics (driveline_state, clutch_contact, clutch_temperatures, the
profile player's clamp_load) carry one message per period, stamped on the period grid. A
recorder that receives such a topic can therefore count what never reached it, whatever
lost it (a publisher's history overwritten while the recorder was starved, a cut link):
with every stamp step a whole multiple of the grid step g, the topic is missing
(last − first) / g − (messages − 1) messages. The grid step is the smallest step seen; a
step that is not a multiple of it (stamps from a clock, several publishers, a restart that
moves the grid) takes the topic off the grid for good, and nothing is counted for it.

The middleware's own message-lost event does not cover everything: with rmw_fastrtps_cpp
it is raised for samples a reliable writer dropped before they were acknowledged (the
reader is told by a GAP), not for samples a keep-last reader history overwrote before
they were taken (measured), and the EventsExecutor offers the callbacks no message info
(publication sequence numbers). The stamps count both, for the topics on a grid; with
rmw_fastrtps the recorder does not arm that event at all (it can deadlock, see recorder).
No rclpy here.
"""
import struct

from clutch_common.stamps import NS_PER_S

_STAMP = struct.Struct('<iI')       # std_msgs/Header.stamp right after the CDR header


def has_header_first(definition):
    """True when a message definition's first field is a std_msgs/Header. Constants
    (``uint8 STATE_OPEN=0``) are no fields and take no bytes: ClutchContact declares its
    states before its header (they hid its whole grid from the recorder's count)."""
    for line in definition.splitlines():
        line = line.split('#', 1)[0].strip()
        if line and '=' not in line:
            return line.split()[0] in ('std_msgs/Header', 'Header')
    return False


class StampGrid:
    """Counts the messages missing from one grid-stamped topic (module doc)."""

    __slots__ = ('first_ns', 'last_ns', 'step_ns', 'messages', 'on_grid')

    def __init__(self):
        self.first_ns = self.last_ns = self.step_ns = None
        self.messages = 0
        self.on_grid = True

    def add(self, data):
        """Take one message's CDR bytes (too short or malformed: the topic leaves the grid)."""
        if not self.on_grid:
            return
        try:
            sec, nanosec = _STAMP.unpack_from(data, 4)
        except struct.error:
            self.on_grid = False
            return
        stamp = sec * NS_PER_S + nanosec        # stamps.join_ns, without its call (4 a period)
        self.messages += 1
        if self.last_ns is None:
            self.first_ns = self.last_ns = stamp
            return
        step = stamp - self.last_ns
        self.last_ns = stamp
        if step <= 0:
            self.on_grid = False
        elif self.step_ns is None or (step < self.step_ns and self.step_ns % step == 0):
            self.step_ns = step
        elif step % self.step_ns:
            self.on_grid = False

    @property
    def missing(self):
        """Messages missing between the first and the last one received (0 off the grid)."""
        if not self.on_grid or self.step_ns is None:
            return 0
        return (self.last_ns - self.first_ns) // self.step_ns - (self.messages - 1)
