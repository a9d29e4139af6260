"""The messages the suite publishes, built from a CoupledResult, and their CDR bytes.

The dynamics messages come from the dynamics node's own mapping (clutch_dynamics.
dynamics_ros); ClutchTemperatures carries THERMAL_FIELDS by name, as thermal_node fills it.
CDR bytes are made with rosbags (zero padding, exact size) from the installed .msg
definitions, because rclpy.serialization may leave uninitialised padding bytes
(NOTES-ros-from-pypi.md).
"""
import numpy as np
from builtin_interfaces.msg import Time
from clutch_msgs.msg import ClampLoad, ClutchTemperatures
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock

from clutch_bag import schemas
from clutch_bringup.coupled import THERMAL_FIELDS
from clutch_dynamics.dynamics_ros import clutch_contact_msg, driveline_state_msg, time_msg

NS_PER_S = 1_000_000_000
NODE_BASE, NODE_NAME, NODE_ARRAY, NODE_SEQUENCE = 1, 2, 3, 4     # rosbags Nodetype values
NUMPY_TYPES = {'float64': np.float64, 'float32': np.float32, 'int8': np.int8, 'uint8': np.uint8,
               'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
               'int64': np.int64, 'uint64': np.uint64, 'byte': np.uint8, 'char': np.uint8}
#: topic -> type of everything the suite's models publish (plus the controller's clamp_load)
SUITE_TOPICS = {'/clamp_load': 'clutch_msgs/msg/ClampLoad',
                '/clock': 'rosgraph_msgs/msg/Clock',
                '/driveline_state': 'clutch_msgs/msg/DrivelineState',
                '/clutch_contact': 'clutch_msgs/msg/ClutchContact',
                '/clutch_temperatures': 'clutch_msgs/msg/ClutchTemperatures'}


def clutch_temperatures_msg(result, row, lining):
    msg = ClutchTemperatures()
    msg.header.stamp = time_msg(int(result.stamp_ns[row]))
    for index, name in enumerate(THERMAL_FIELDS):
        setattr(msg, name, float(result.thermal[row, index]))
    msg.lining = lining
    return msg


def clock_msg(stamp_ns):
    return Clock(clock=time_msg(int(stamp_ns)))


def clamp_load_msg(stamp_ns, clamp_load_N, source_id, pedal_position=float('nan')):
    msg = ClampLoad(clamp_load=float(clamp_load_N), pedal_position=pedal_position,
                    source_id=source_id)
    msg.header.stamp = time_msg(int(stamp_ns))
    return msg


def expected_messages(result):
    """{topic: [message per row]} the dynamics and thermal nodes publish for this result."""
    samples = result.samples()
    stamps = [int(s) for s in result.stamp_ns]
    out = {'/clock': [clock_msg(s) for s in stamps],
           '/driveline_state': [driveline_state_msg(x, s) for x, s in zip(samples, stamps)],
           '/clutch_contact': [clutch_contact_msg(x, s) for x, s in zip(samples, stamps)]}
    if result.network is not None:
        lining = result.network.params.lining
        out['/clutch_temperatures'] = [clutch_temperatures_msg(result, k, lining)
                                       for k in range(len(stamps))]
    return out


def fields(msg):
    """A message as nested plain values (dicts, lists, floats): comparable across rclpy
    and rosbags objects, exactly (NaN compared as equal to NaN by its repr)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        names = msg.get_fields_and_field_types()
    elif hasattr(msg, '__dataclass_fields__'):
        names = [n for n in msg.__dataclass_fields__ if n != '__msgtype__']
    else:
        if isinstance(msg, (list, tuple, np.ndarray)) or type(msg).__name__ == 'array':
            return [fields(x) for x in msg]
        if isinstance(msg, float) or isinstance(msg, np.floating):
            return float(msg) if msg == msg else 'nan'
        if isinstance(msg, np.integer):
            return int(msg)
        return msg
    return {name: fields(getattr(msg, name)) for name in names}


class CdrSerializer:
    """rclpy message -> CDR bytes through rosbags, types from the installed definitions."""

    def __init__(self):
        self.store = get_typestore(Stores.EMPTY)

    def _register(self, type_name):
        if type_name not in self.store.fielddefs:
            types = get_types_from_msg(schemas.full_definition(type_name), type_name)
            self.store.register({k: v for k, v in types.items() if k not in self.store.fielddefs})

    def _convert(self, value, type_name):
        """rclpy message -> rosbags message of type_name (fielddefs: (consts, fields))."""
        kwargs = {name: self._value(getattr(value, name), spec)
                  for name, spec in self.store.fielddefs[type_name][1]}
        return self.store.types[type_name](**kwargs)

    def _value(self, value, spec):
        kind, detail = int(spec[0]), spec[1]
        if kind == NODE_NAME:
            return self._convert(value, detail)
        if kind in (NODE_ARRAY, NODE_SEQUENCE):
            inner = detail[0]
            if int(inner[0]) == NODE_BASE and inner[1][0] in NUMPY_TYPES:
                return np.asarray(value, dtype=NUMPY_TYPES[inner[1][0]])
            return [self._value(v, inner) for v in value]
        return value

    def serialize(self, msg, type_name):
        self._register(type_name)
        return bytes(self.store.serialize_cdr(self._convert(msg, type_name), type_name))
