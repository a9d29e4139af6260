"""The one mapping from the driveline's record rows to DrivelineState and ClutchContact
bytes (no rclpy): used by the dynamics node, the re-simulation's bags and the tests.

A record row (kernel.record_row layout) holds the state at the end of a period; the
messages carry it field for field: DrivelineState the per-coordinate angle, speed and
acceleration plus engine torque, road-load torque and vehicle speed; ClutchContact the
friction mode, torque, the two face speeds and their slip, the sliding speed at the
Table 1 radius, mu, the clamp load and lining temperature in use, the frictional power
and the cumulative friction work (the one quantity that couples dynamics and thermal).
The numbers are those of DrivelineSimulator.sample_from_record, bit for bit (tested).

The bytes are those of clutch_common.cdr's writers (tested), written by one compiled call
into a copy of each message made once (its names, lengths and padding never change): the
stamp, the mode and the numbers of the row go to their offsets, and a period costs that
call and two copies of the bytes instead of a list of the row and two struct packs of
fifty values (4.5 -> 1.5 us a row, measured warm).
"""
import numpy as np
from numba import njit

from clutch_common.cdr import CONTACT_FIELDS, STATE_SCALARS, ClutchContactWriter, DrivelineStateWriter
from clutch_common.compiled import contiguous_float64, entry_point
from clutch_common.stamps import split_ns

from clutch_dynamics import kernel as r

#: the row numbers ClutchContact carries as they are, by CONTACT_FIELDS name (the face
#: speeds are the driving and driven coordinates' speeds; slip and sliding speed computed)
_CONTACT_ROW = {'friction_torque': r.R_FRICTION_TORQUE, 'friction_coefficient': r.R_MU,
                'clamp_load': r.R_CLAMP, 'lining_temperature': r.R_TEMPERATURE,
                'friction_power': r.R_FRICTION_POWER, 'friction_work': r.R_W_FRICTION}
_STATE_ROW = (r.R_ENGINE_TORQUE, r.R_ROAD_TORQUE, r.R_VEHICLE_SPEED)    # STATE_SCALARS
assert len(_STATE_ROW) == len(STATE_SCALARS)


class _Message:
    """One message's bytes in float64 words, starting 4 bytes into the first: the payload
    (after the 4-byte encapsulation) then starts on a word, so every float64 field, which
    CDR aligns to 8 from the payload's start, is one word."""

    def __init__(self, template):
        self.words = np.zeros((len(template) + 4 + 7) // 8)
        octets = self.words.view(np.uint8)
        octets[4:4 + len(template)] = np.frombuffer(template, np.uint8)
        self.octets, self.uint32s = octets, self.words.view(np.uint32)
        self.view = memoryview(octets)[4:4 + len(template)]     # bytes(view): the message

    @staticmethod
    def word(payload_at):
        return 1 + payload_at // 8

    @staticmethod
    def uint32(payload_at):
        return 2 + payload_at // 4

    @staticmethod
    def octet(payload_at):
        return 8 + payload_at


@njit(cache=True, _nrt=False)
def _write(row, sec, nanosec, state_words, state_uint32s, state_plan, contact_words,
           contact_uint32s, contact_octets, contact_plan, at, sliding_radius_m):
    """The stamp and the row's numbers into both messages (_Message buffers): plans are
    (row index, word) pairs; at = (uint32 index of sec in the state, in the contact,
    contact octet of the mode, words of flywheel speed, disc speed, slip, sliding speed)."""
    state_uint32s[at[0]] = sec
    state_uint32s[at[0] + 1] = nanosec
    contact_uint32s[at[1]] = sec
    contact_uint32s[at[1] + 1] = nanosec
    for k in range(state_plan.shape[0]):
        state_words[state_plan[k, 1]] = row[state_plan[k, 0]]
    for k in range(contact_plan.shape[0]):
        contact_words[contact_plan[k, 1]] = row[contact_plan[k, 0]]
    contact_octets[at[2]] = int(row[r.R_MODE])
    slip = contact_words[at[3]] - contact_words[at[4]]
    contact_words[at[5]] = slip
    contact_words[at[6]] = abs(slip) * sliding_radius_m


class SampleWriters:
    """CDR bytes of one simulator's record rows."""

    def __init__(self, simulator):
        n = len(simulator.names)
        driving = simulator.names.index(simulator.topology.clutch_driving)
        driven = simulator.names.index(simulator.topology.clutch_driven)
        self._sliding_radius_m = simulator.params.sliding_speed_radius_m
        state_writer = DrivelineStateWriter(simulator.names)
        contact_writer = ClutchContactWriter(simulator.lining.name)
        self._state = _Message(state_writer.write(0, [0.0] * n, [0.0] * n, [0.0] * n,
                                                  (0.0,) * len(STATE_SCALARS)))
        self._contact = _Message(contact_writer.write(0, 0, (0.0,) * len(CONTACT_FIELDS)))
        word = _Message.word
        v0 = r.R_SCALARS + n
        state_plan = [(r.R_SCALARS + array * n + i, word(at) + i)
                      for array, at in enumerate(state_writer.arrays_at) if at is not None
                      for i in range(n)]
        state_plan += [(row, word(state_writer.scalars_at) + i) for i, row in enumerate(_STATE_ROW)]
        field = {name: word(contact_writer.values_at) + i for i, name in enumerate(CONTACT_FIELDS)}
        contact_plan = [(row, field[name]) for name, row in _CONTACT_ROW.items()]
        contact_plan += [(v0 + driving, field['flywheel_speed']), (v0 + driven, field['disc_speed'])]
        self._plans = (np.array(state_plan, dtype=np.int64).reshape(-1, 2),
                       np.array(contact_plan, dtype=np.int64).reshape(-1, 2))
        self._at = np.array([_Message.uint32(state_writer.stamp_at),
                             _Message.uint32(contact_writer.stamp_at),
                             _Message.octet(contact_writer.state_at),
                             field['flywheel_speed'], field['disc_speed'], field['slip_speed'],
                             field['sliding_speed']], dtype=np.int64)
        state, contact, (state_plan, contact_plan) = self._state, self._contact, self._plans
        #: _write's arguments after row, sec and nanosec
        self._buffers = (state.words, state.uint32s, state_plan, contact.words, contact.uint32s,
                         contact.octets, contact_plan, self._at, self._sliding_radius_m)
        # _write's entry point (clutch_common.compiled) for contiguous float64 rows, made
        # (compiled, or loaded from numba's cache) now and not at the first period
        self._compiled = entry_point(_write, np.zeros(r.record_width(n)), 0, 0, *self._buffers)

    def messages(self, row, stamp_ns):
        """(DrivelineState bytes, ClutchContact bytes) of one record row."""
        sec, nanosec = split_ns(stamp_ns)
        if not contiguous_float64(row):
            _write(row, sec, nanosec, *self._buffers)    # another kind of row: numba's dispatcher
        else:
            self._compiled(row, sec, nanosec, *self._buffers)
        return bytes(self._state.view), bytes(self._contact.view)
