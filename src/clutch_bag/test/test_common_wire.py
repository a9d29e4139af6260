"""The wire contract (clutch_common): CDR bytes written without rclpy messages equal the
bytes of the same rclpy message on the wire, byte for byte, readers give back every field and reject malformed bytes
with CdrError, the friction-mode enum equals the message constants, and the record ->
message mapping gives the numbers of DrivelineSimulator.sample_from_record."""
import math
import struct

import numpy as np
import pytest
from clutch_msgs.msg import ClampLoad, ClutchContact, ClutchTemperatures, DrivelineState
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock

from clutch_bag import schemas
from clutch_common import cdr
from clutch_common.stamps import split_ns
from clutch_dynamics.dynamics_messages import SampleWriters
from clutch_dynamics.friction import FrictionMode
from clutch_dynamics.simulator import DrivelineSimulator

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
stamps = st.integers(min_value=0, max_value=2**31 * 10**9 - 1)
names = st.text(st.characters(codec='utf-8', exclude_characters='\x00'), max_size=12)  # ROS strings: UTF-8, no NUL


def stamped(msg, stamp_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = split_ns(stamp_ns)
    return msg


STORE = get_typestore(Stores.EMPTY)
for _type in ('clutch_msgs/msg/ClampLoad', 'clutch_msgs/msg/ClutchContact',
              'clutch_msgs/msg/ClutchTemperatures', 'clutch_msgs/msg/DrivelineState',
              'rosgraph_msgs/msg/Clock'):
    STORE.register({k: v for k, v in get_types_from_msg(schemas.full_definition(_type), _type).items()
                    if k not in STORE.fielddefs})


def reference_bytes(msg):
    """The CDR bytes of an rclpy message as a subscriber in another process receives them:
    rclpy's serialization (which can leave uninitialised padding) read back, written by
    rosbags' independent CDR writer (zero padding, exact size), then zeros up to a multiple
    of 4 bytes, as Fast DDS pads the serialized payload between processes."""
    type_name = type(msg).__module__.split('.')[0] + '/msg/' + type(msg).__name__
    exact = bytes(STORE.serialize_cdr(STORE.deserialize_cdr(serialize_message(msg), type_name),
                                      type_name))
    return exact + bytes(-len(exact) % 4)


@settings(max_examples=60, deadline=None)
@given(stamps, st.integers(0, 3), st.lists(finite, min_size=10, max_size=10), names)
def test_clutch_contact_bytes_equal_the_wire_bytes(stamp, state, values, lining):
    msg = stamped(ClutchContact(state=state, lining=lining,
                                **dict(zip(cdr.CONTACT_FIELDS, values))), stamp)
    data = cdr.ClutchContactWriter(lining).write(stamp, state, values)
    assert data == reference_bytes(msg)
    reading = cdr.read_clutch_contact(data)
    assert (reading.stamp_ns, reading.state, list(reading.values), reading.lining) == \
        (stamp, state, values, lining)


@settings(max_examples=60, deadline=None)
@given(stamps, st.lists(finite, min_size=7, max_size=7), names)
def test_clutch_temperatures_bytes_equal_the_wire_bytes(stamp, values, lining):
    msg = stamped(ClutchTemperatures(lining=lining, **dict(zip(cdr.TEMPERATURE_FIELDS, values))),
                  stamp)
    data = cdr.ClutchTemperaturesWriter(lining).write(stamp, values)
    assert data == reference_bytes(msg)
    assert cdr.read_clutch_temperatures(data) == (stamp, tuple(values), lining)


@settings(max_examples=40, deadline=None)
@given(stamps, st.lists(names, min_size=1, max_size=11), st.data())
def test_driveline_state_bytes_equal_the_wire_bytes(stamp, inertia_names, data):
    n = len(inertia_names)
    arrays = [data.draw(st.lists(finite, min_size=n, max_size=n)) for _ in range(3)]
    scalars = data.draw(st.lists(finite, min_size=3, max_size=3))
    msg = stamped(DrivelineState(inertia_names=inertia_names, angle=arrays[0],
                                 angular_velocity=arrays[1], angular_acceleration=arrays[2],
                                 **dict(zip(cdr.STATE_SCALARS, scalars))), stamp)
    data_bytes = cdr.DrivelineStateWriter(inertia_names).write(stamp, *arrays, scalars)
    assert data_bytes == reference_bytes(msg)
    reading = cdr.read_driveline_state(data_bytes)
    assert reading.names == inertia_names and list(reading.angular_velocity) == arrays[1]


@settings(max_examples=60, deadline=None)
@given(stamps, finite, st.one_of(finite, st.just(math.nan)), names, st.one_of(st.none(), finite), finite)
def test_clamp_load_and_clock_bytes_equal_the_wire_bytes(stamp, load, pedal, source, demand, brake):
    msg = stamped(ClampLoad(clamp_load=load, pedal_position=pedal, source_id=source,
                            engine_torque_commanded=demand is not None,
                            engine_torque_demand=0.0 if demand is None else demand,
                            brake_torque=brake), stamp)
    data = cdr.write_clamp_load(stamp, load, pedal, source, demand, brake)
    assert data == reference_bytes(msg)
    command = cdr.read_clamp_load(data)
    assert command == (stamp, load, command.pedal_position, source, demand, brake)
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = split_ns(stamp)
    assert cdr.write_clock(stamp) == reference_bytes(clock)
    assert cdr.read_clock(cdr.write_clock(stamp)) == stamp


def test_a_clamp_load_with_a_frame_id_is_read_like_rclpy_reads_it():
    msg = stamped(ClampLoad(clamp_load=5.0, pedal_position=0.5, source_id='ecu'), 7)
    msg.header.frame_id = 'clutch_actuator'
    command = cdr.read_clamp_load(serialize_message(msg))
    assert command == (7, 5.0, 0.5, 'ecu', None, 0.0)


def walked(kind, data):
    """What the field-by-field CdrReader makes of a message (the readers' general path)."""
    reader = cdr.CdrReader(data)
    stamp = reader.header_stamp_ns()
    if kind == 'clamp_load':
        load, pedal = reader.float64s(2)
        commanded = reader.uint8()
        demand, brake = reader.float64s(2)
        return (stamp, load, pedal, reader.string(), demand if commanded else None, brake)
    if kind == 'contact':
        state = reader.uint8()
        return (stamp, state, reader.float64s(len(cdr.CONTACT_FIELDS)), reader.string())
    return (stamp, reader.float64s(len(cdr.TEMPERATURE_FIELDS)), reader.string())


READERS = {'clamp_load': cdr.read_clamp_load, 'contact': cdr.read_clutch_contact,
           'temperatures': cdr.read_clutch_temperatures}


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(READERS)), stamps, st.data())
def test_the_readers_fast_path_reads_what_the_field_walk_reads(kind, stamp, data):
    """The one-unpack path of the suite's own form and the CdrReader walk agree on the
    suite's bytes and on them with any one byte changed (repr: NaN-safe)."""
    if kind == 'clamp_load':
        message = cdr.write_clamp_load(stamp, 5.0, 0.25, data.draw(names), -30.0, 100.0)
    elif kind == 'contact':
        message = cdr.ClutchContactWriter(data.draw(names)).write(stamp, 2, tuple(range(10)))
    else:
        message = cdr.ClutchTemperaturesWriter(data.draw(names)).write(stamp, tuple(range(7)))
    index = data.draw(st.integers(0, len(message) - 1))
    changed = message[:index] + bytes([data.draw(st.integers(0, 255))]) + message[index + 1:]
    for candidate in (message, changed):
        try:
            expected = walked(kind, candidate)
        except cdr.CdrError:
            with pytest.raises(cdr.CdrError):
                READERS[kind](candidate)
            continue
        assert repr(tuple(READERS[kind](candidate))) == repr(expected)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=120))
def test_malformed_bytes_are_a_cdr_error_never_another_exception(data):
    for reader in (cdr.read_clamp_load, cdr.read_clutch_contact, cdr.read_clutch_temperatures,
                   cdr.read_driveline_state, cdr.read_clock):
        try:
            reader(data)
        except cdr.CdrError:
            pass


def test_truncated_and_unterminated_messages_are_rejected():
    data = cdr.write_clamp_load(1, 2.0, 0.0, 'abcdef')
    exact = data[:data.index(b'abcdef') + 7]                # without the trailing padding
    assert len(data) % 4 == 0 and data[len(exact):] == bytes(len(data) - len(exact))
    with pytest.raises(cdr.CdrError):
        cdr.read_clamp_load(exact[:-3])
    with pytest.raises(cdr.CdrError, match='NUL'):
        cdr.read_clamp_load(exact[:-1] + b'x')
    with pytest.raises(cdr.CdrError, match='encapsulation'):
        cdr.read_clamp_load(b'\x00\x00' + data[2:])
    huge = bytearray(cdr.write_clamp_load(1, 2.0, 0.0, 'abc'))   # 'abc' + NUL: no padding
    struct.pack_into('<I', huge, len(huge) - 8, 2**31)     # source_id length far too big
    with pytest.raises(cdr.CdrError):
        cdr.read_clamp_load(bytes(huge))


def test_the_friction_mode_enum_is_the_message_constants():
    constants = {name: getattr(ClutchContact, name) for name in dir(ClutchContact)
                 if name.startswith('STATE_')}
    assert constants == {f'STATE_{mode.name}': int(mode) for mode in FrictionMode}


def test_record_rows_map_onto_the_messages_of_the_sample():
    """The node's bytes carry the numbers of sample_from_record (the offline reading)."""
    sim = DrivelineSimulator.from_config(lining='worn')
    writers = SampleWriters(sim)
    for k in range(1, 40):
        sim.advance(k * 0.005, 4000.0, 25.0)
        row, sample = sim.record(), sim.sample()
        stamp = k * 5_000_000
        state_bytes, contact_bytes = writers.messages(row, stamp)
        state = deserialize_message(state_bytes, DrivelineState)
        assert list(state.inertia_names) == list(sample.names)
        assert state.angular_velocity.tolist() == sample.omega.tolist()
        assert state.angular_acceleration.tolist() == sample.alpha.tolist()
        assert state.vehicle_speed == sample.vehicle_speed
        contact = deserialize_message(contact_bytes, ClutchContact)
        assert contact.state == int(sample.mode) and contact.lining == 'worn'
        for name in cdr.CONTACT_FIELDS:
            assert getattr(contact, name) == getattr(sample, name), name
    assert np.isfinite(row).all()


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(min_value=0, max_value=80_000_000), min_size=1, max_size=400))
def test_timing_histogram_percentiles_are_within_one_bin_above_the_exact_ones(durations):
    from clutch_common.timing_histogram import BIN_NS, TimingHistogram
    histogram = TimingHistogram()
    for d in durations:
        histogram.add(d)
    ordered = sorted(durations)
    for p, got in zip((50, 90, 99, 100), histogram.percentiles_ns([50, 90, 99, 100])):
        exact = ordered[max(1, math.ceil(p / 100 * len(ordered))) - 1]
        assert exact <= got <= exact + BIN_NS or (got == histogram.max_ns and exact <= got)
    assert histogram.max_ns == max(durations)
    histogram.reset()
    assert histogram.percentiles_ns([50]) == [] and histogram.count == 0


def test_timing_histogram_adds_a_sample_without_a_python_call():
    from clutch_common.timing_histogram import TimingHistogram
    histogram = TimingHistogram()
    assert type(histogram.add).__name__ == 'builtin_function_or_method'   # the 1 kHz paths' cost
    histogram.add(25_000)
    histogram.reset()
    histogram.add(-5)                     # counts as 0: the first bin's upper edge, capped at the max
    assert histogram.count == 1 and histogram.percentiles_ns([50]) == [-5] and histogram.max_ns == -5


def test_the_compiled_message_writer_gives_the_cdr_writers_bytes_for_any_row():
    """SampleWriters writes both messages in one compiled call: the bytes of
    cdr.DrivelineStateWriter / ClutchContactWriter for the row's numbers (the mapping
    written out here), for any numbers, stamps and rows (a strided one too)."""
    from clutch_dynamics import kernel as r
    sim = DrivelineSimulator.from_config(lining='worn')
    writers, n = SampleWriters(sim), len(sim.names)
    state_writer, contact_writer = cdr.DrivelineStateWriter(sim.names), cdr.ClutchContactWriter('worn')
    flywheel_at = r.R_SCALARS + n + sim.names.index(sim.topology.clutch_driving)
    disc_at = r.R_SCALARS + n + sim.names.index(sim.topology.clutch_driven)
    rng = np.random.default_rng(5)
    rows = rng.normal(size=(200, r.record_width(n))) * 1e3
    rows[:, r.R_MODE] = rng.integers(0, 3, 200)
    rows[1, r.R_SCALARS], rows[2, flywheel_at], rows[3, r.R_MU] = math.nan, -0.0, math.inf
    stamps = [0, 999_999_999, -5] + rng.integers(-2 ** 31 * 10 ** 9, 2 ** 31 * 10 ** 9, 197).tolist()
    for row, given_row, stamp in zip(rows, np.asfortranarray(rows), stamps):
        v = row.tolist()
        q0, v0 = r.R_SCALARS, r.R_SCALARS + n
        slip = v[flywheel_at] - v[disc_at]
        expected = (
            state_writer.write(stamp, v[q0:v0], v[v0:v0 + n], v[v0 + n:v0 + 2 * n],
                               (v[r.R_ENGINE_TORQUE], v[r.R_ROAD_TORQUE], v[r.R_VEHICLE_SPEED])),
            contact_writer.write(stamp, int(v[r.R_MODE]), (
                v[r.R_FRICTION_TORQUE], v[flywheel_at], v[disc_at], slip,
                abs(slip) * sim.params.sliding_speed_radius_m, v[r.R_MU], v[r.R_CLAMP],
                v[r.R_TEMPERATURE], v[r.R_FRICTION_POWER], v[r.R_W_FRICTION])))
        assert writers.messages(row, stamp) == expected
        assert writers.messages(given_row, stamp) == expected       # strided: the dispatcher's
