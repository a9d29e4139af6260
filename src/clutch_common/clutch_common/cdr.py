"""CDR bytes of the suite's messages, written and read without rclpy message objects.

The nodes publish serialized bytes and take raw bytes on their per-period paths: building
an rclpy message object and having rclpy convert it costs more than the physics of a
period (measured: 23 us to build and publish a DrivelineState against 13 us for the same
bytes published raw). These are exactly the bytes a subscriber in another process
receives for the same rclpy message (tests compare them byte for byte): XCDR1 plain CDR,
little endian (encapsulation ``00 01 00 00``), every primitive aligned to its size counted
from the end of the 4-byte encapsulation header, strings as uint32 length (with the NUL)
+ UTF-8 + NUL, sequences as uint32 count + elements, and zero bytes up to a multiple of 4
(Fast DDS pads the serialized payload so between processes; within one process it would
pass the bytes unpadded, so a composed suite and separate processes record the same
bytes only because the writers pad).

Writers are `struct.Struct` layouts built once per fixed shape (a lining name, a list of
inertia names); readers walk the bytes with `CdrReader` and raise `CdrError` on anything
malformed, so a hostile publisher's bytes cost a rejection, never an exception elsewhere.
The field tuples below name the float64 fields in message order; the models' record
mappings use them, so the message layout is written down once.
"""
import functools
import struct
from typing import NamedTuple

from clutch_common.stamps import NS_PER_S, split_ns

ENCAPSULATION = b'\x00\x01\x00\x00'      # CDR_LE, no options

#: ClutchContact float64 fields after ``state``, in message order
CONTACT_FIELDS = ('friction_torque', 'flywheel_speed', 'disc_speed', 'slip_speed',
                  'sliding_speed', 'friction_coefficient', 'clamp_load', 'lining_temperature',
                  'friction_power', 'friction_work')
#: ClutchTemperatures float64 fields, in message order
TEMPERATURE_FIELDS = ('disc_temperature', 'flywheel_temperature', 'pressure_plate_temperature',
                      'heat_generated', 'heat_stored', 'heat_convected', 'heat_conducted_out')
#: DrivelineState float64 fields after the three per-inertia arrays
STATE_SCALARS = ('engine_torque', 'resistive_torque', 'vehicle_speed')


class CdrError(ValueError):
    """Bytes that are not a well-formed CDR message of the expected type."""


class _Layout:
    """Builds one struct format of a message whose shape is fixed, padding included."""

    def __init__(self):
        self.parts = ['<4s']
        self.pos = 0                     # offset in the payload (after the encapsulation)

    def _align(self, size):
        pad = (-self.pos) % size
        if pad:
            self.parts.append(f'{pad}x')
            self.pos += pad

    def primitive(self, code, count=1):
        """count values of struct code, aligned; returns their offset in the payload."""
        size = struct.calcsize('<' + code)
        self._align(size)
        at = self.pos
        self.parts.append(f'{count}{code}' if count != 1 else code)
        self.pos += size * count
        return at

    def fixed_string(self, encoded):
        self.primitive('I')
        self.parts.append(f'{len(encoded)}sx')
        self.pos += len(encoded) + 1

    def header(self):
        """std_msgs/Header with an empty frame_id: sec, nanosec (arguments), then '' ;
        returns the offset of sec in the payload (nanosec follows it)."""
        at = self.primitive('i')
        self.primitive('I')
        self.primitive('I')              # frame_id length 1 (argument)
        self.parts.append('x')           # its NUL
        self.pos += 1
        return at

    def struct(self):
        """The format, with the trailing zeros up to a multiple of 4 bytes."""
        pad = (-self.pos) % 4
        return struct.Struct(''.join(self.parts) + (f'{pad}x' if pad else ''))


def _encoded(text):
    return str(text).encode('utf-8')


class ClutchContactWriter:
    """clutch_msgs/ClutchContact bytes for one lining name."""

    def __init__(self, lining):
        self.lining = _encoded(lining)
        layout = _Layout()
        #: payload offsets of the header's sec, the state and the first of the values
        self.stamp_at = layout.header()
        self.state_at = layout.primitive('B')
        self.values_at = layout.primitive('d', len(CONTACT_FIELDS))
        layout.fixed_string(self.lining)
        self._struct = layout.struct()

    def write(self, stamp_ns, state, values):
        """values: the CONTACT_FIELDS in order [SI units, see the .msg]."""
        sec, nanosec = split_ns(stamp_ns)
        return self._struct.pack(ENCAPSULATION, sec, nanosec, 1, state, *values,
                                 len(self.lining) + 1, self.lining)


class ClutchTemperaturesWriter:
    """clutch_msgs/ClutchTemperatures bytes for one lining name."""

    def __init__(self, lining):
        self.lining = _encoded(lining)
        layout = _Layout()
        layout.header()
        layout.primitive('d', len(TEMPERATURE_FIELDS))
        layout.fixed_string(self.lining)
        self._struct = layout.struct()

    def write(self, stamp_ns, values):
        """values: the TEMPERATURE_FIELDS in order [degC, J]."""
        sec, nanosec = split_ns(stamp_ns)
        return self._struct.pack(ENCAPSULATION, sec, nanosec, 1, *values,
                                 len(self.lining) + 1, self.lining)


class DrivelineStateWriter:
    """clutch_msgs/DrivelineState bytes for one list of inertia names."""

    def __init__(self, names):
        self.names = tuple(_encoded(name) for name in names)
        n = len(self.names)
        layout = _Layout()
        #: payload offsets of the header's sec, the first number of each per-inertia array
        #: (angle, angular_velocity, angular_acceleration) and of the STATE_SCALARS
        self.stamp_at = layout.header()
        layout.primitive('I')                        # inertia_names count
        for name in self.names:
            layout.fixed_string(name)
        self.arrays_at = []
        for _ in range(3):                           # angle, angular_velocity, angular_acceleration
            layout.primitive('I')
            self.arrays_at.append(layout.primitive('d', n) if n else None)
        self.scalars_at = layout.primitive('d', len(STATE_SCALARS))
        self._struct = layout.struct()
        self._names_args = [n]
        for name in self.names:
            self._names_args += [len(name) + 1, name]

    def write(self, stamp_ns, angle, angular_velocity, angular_acceleration, scalars):
        """Per-inertia sequences [rad, rad/s, rad/s^2] (length = len(names)) and the
        STATE_SCALARS [N m, N m, m/s]."""
        n = len(self.names)
        sec, nanosec = split_ns(stamp_ns)
        return self._struct.pack(ENCAPSULATION, sec, nanosec, 1, *self._names_args,
                                 n, *angle, n, *angular_velocity, n, *angular_acceleration,
                                 *scalars)


_CLOCK = struct.Struct('<4siI')


def write_clock(stamp_ns):
    """rosgraph_msgs/Clock bytes."""
    sec, nanosec = split_ns(stamp_ns)
    return _CLOCK.pack(ENCAPSULATION, sec, nanosec)


def write_clamp_load(stamp_ns, clamp_load_N, pedal_position, source_id,
                     engine_torque_demand_Nm=None, brake_torque_Nm=0.0):
    """clutch_msgs/ClampLoad bytes (frame_id empty); engine_torque_demand_Nm None: not
    commanded (engine_torque_commanded false, demand 0)."""
    source = _encoded(source_id)
    sec, nanosec = split_ns(stamp_ns)
    commanded = engine_torque_demand_Nm is not None
    return _clamp_load_layout(len(source)).pack(
        ENCAPSULATION, sec, nanosec, 1, clamp_load_N, pedal_position, commanded,
        engine_torque_demand_Nm if commanded else 0.0, brake_torque_Nm, len(source) + 1, source)


@functools.lru_cache(maxsize=64)
def _clamp_load_layout(source_bytes):
    """The ClampLoad struct for a source_id of source_bytes bytes: the header ends at 13,
    padded to 16; the bool at 32 is padded to the float64 at 40; the string ends the payload
    at 60 + len + 1, padded to a multiple of 4."""
    return struct.Struct(f'<4siIIx3xdd?7xddI{source_bytes}sx{(-(source_bytes + 1)) % 4}x')


class CdrReader:
    """Walks CDR bytes field by field; every read raises CdrError when the bytes end early
    or hold something impossible (a string without its NUL, not UTF-8)."""

    __slots__ = ('data', 'pos')

    def __init__(self, data):
        if len(data) < 4 or data[:2] != ENCAPSULATION[:2]:
            raise CdrError('not little-endian plain CDR (encapsulation header missing)')
        self.data = data
        self.pos = 4

    def _take(self, fmt, size):
        self.pos += (-(self.pos - 4)) % size
        end = self.pos + size
        if end > len(self.data):
            raise CdrError(f'message ends at byte {len(self.data)}, expected at least {end}')
        value = struct.unpack_from(fmt, self.data, self.pos)[0]
        self.pos = end
        return value

    def uint8(self):
        return self._take('<B', 1)

    def int32(self):
        return self._take('<i', 4)

    def uint32(self):
        return self._take('<I', 4)

    def float64(self):
        return self._take('<d', 8)

    def float64s(self, count):
        if count:
            self.pos += (-(self.pos - 4)) % 8
        end = self.pos + 8 * count
        if end > len(self.data):
            raise CdrError(f'message ends at byte {len(self.data)}, expected at least {end}')
        values = struct.unpack_from(f'<{count}d', self.data, self.pos)
        self.pos = end
        return values

    def float64_sequence(self):
        return self.float64s(self.uint32())

    def string(self):
        length = self.uint32()
        end = self.pos + length
        if length < 1 or end > len(self.data) or self.data[end - 1] != 0:
            raise CdrError('malformed string (length, or no NUL at its end)')
        try:
            text = bytes(self.data[self.pos:end - 1]).decode('utf-8')
        except UnicodeDecodeError as error:
            raise CdrError(f'string is not UTF-8: {error}') from None
        self.pos = end
        return text

    def string_sequence(self):
        count = self.uint32()
        if count > len(self.data):
            raise CdrError(f'sequence of {count} strings cannot fit in {len(self.data)} bytes')
        return [self.string() for _ in range(count)]

    def header_stamp_ns(self):
        """A std_msgs/Header: its stamp [ns] (frame_id read and dropped)."""
        sec = self.int32()
        nanosec = self.uint32()
        self.string()
        return sec * NS_PER_S + nanosec


class _Canonical:
    """The fixed start of one message type as the suite writes it (an empty frame_id, then
    the fixed fields, then the length of the one string that ends it), read with one
    struct unpack: the readers' fast path. Anything else (another frame_id, short bytes, a
    string without its NUL, not UTF-8) is left to CdrReader, which reads every form and
    names what is wrong (the same values where both read; tests)."""

    __slots__ = ('_struct', 'size')
    FRAME_ID_NUL = 4 + 12        # the NUL of an empty frame_id: after sec, nanosec, length 1

    def __init__(self, *fixed):
        layout = _Layout()
        layout.header()
        for code, count in fixed:
            layout.primitive(code, count)
        layout.primitive('I')                    # the closing string's length
        self._struct = struct.Struct(''.join(layout.parts))
        self.size = self._struct.size

    def read(self, data):
        """(every field of the struct: the encapsulation, sec, nanosec, the frame_id length
        1, the fixed fields, the string's length; the closing string), or None."""
        size = self.size
        if len(data) < size or data[1] != 1 or data[0] != 0 or data[self.FRAME_ID_NUL] != 0:
            return None
        fields = self._struct.unpack_from(data)
        length = fields[-1]
        end = size + length
        if fields[3] != 1 or length < 1 or end > len(data) or data[end - 1] != 0:
            return None
        try:
            return fields, str(data[size:end - 1], 'utf-8')
        except UnicodeDecodeError:
            return None


# the fixed fields of each message after its header (sec, nanosec, frame_id length)
_CLAMP_LOAD = _Canonical(('d', 2), ('B', 1), ('d', 2))
_CONTACT = _Canonical(('B', 1), ('d', len(CONTACT_FIELDS)))
_TEMPERATURES = _Canonical(('d', len(TEMPERATURE_FIELDS)))


class ClampLoadCommand(NamedTuple):
    stamp_ns: int
    clamp_load: float        # [N]
    pedal_position: float    # [0..1] or NaN
    source_id: str
    engine_torque_demand: object = None   # [N m], None when not commanded
    brake_torque: float = 0.0             # [N m]


def read_clamp_load(data):
    """A ClampLoadCommand from clutch_msgs/ClampLoad bytes (CdrError if malformed)."""
    canonical = _CLAMP_LOAD.read(data)
    if canonical is not None:         # (_, sec, nanosec, _, load, pedal, commanded, demand, brake, _)
        f, source = canonical
        return ClampLoadCommand(f[1] * NS_PER_S + f[2], f[4], f[5], source, f[7] if f[6] else None, f[8])
    reader = CdrReader(data)
    stamp = reader.header_stamp_ns()
    load, pedal = reader.float64s(2)
    commanded = reader.uint8()
    demand, brake = reader.float64s(2)
    return ClampLoadCommand(stamp, load, pedal, reader.string(),
                            demand if commanded else None, brake)


class ContactReading(NamedTuple):
    stamp_ns: int
    state: int
    values: tuple            # CONTACT_FIELDS
    lining: str

    def field(self, name):
        return self.values[CONTACT_FIELDS.index(name)]


def read_clutch_contact(data):
    canonical = _CONTACT.read(data)
    if canonical is not None:         # (_, sec, nanosec, _, state, *values, _)
        f, lining = canonical
        return ContactReading(f[1] * NS_PER_S + f[2], f[4], f[5:-1], lining)
    reader = CdrReader(data)
    stamp = reader.header_stamp_ns()
    state = reader.uint8()
    values = reader.float64s(len(CONTACT_FIELDS))
    return ContactReading(stamp, state, values, reader.string())


class TemperaturesReading(NamedTuple):
    stamp_ns: int
    values: tuple            # TEMPERATURE_FIELDS
    lining: str


def read_clutch_temperatures(data):
    canonical = _TEMPERATURES.read(data)
    if canonical is not None:         # (_, sec, nanosec, _, *values, _)
        f, lining = canonical
        return TemperaturesReading(f[1] * NS_PER_S + f[2], f[4:-1], lining)
    reader = CdrReader(data)
    stamp = reader.header_stamp_ns()
    values = reader.float64s(len(TEMPERATURE_FIELDS))
    return TemperaturesReading(stamp, values, reader.string())


class StateReading(NamedTuple):
    stamp_ns: int
    names: list
    angle: tuple
    angular_velocity: tuple
    angular_acceleration: tuple
    scalars: tuple           # STATE_SCALARS


def read_driveline_state(data):
    reader = CdrReader(data)
    stamp = reader.header_stamp_ns()
    names = reader.string_sequence()
    arrays = [reader.float64_sequence() for _ in range(3)]
    return StateReading(stamp, names, *arrays, reader.float64s(len(STATE_SCALARS)))


def read_clock(data):
    """Stamp [ns] of rosgraph_msgs/Clock bytes."""
    reader = CdrReader(data)
    sec = reader.int32()
    return sec * NS_PER_S + reader.uint32()
