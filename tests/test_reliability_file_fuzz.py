"""Fuzz the loaders that take files: random bytes, truncated and type-mangled versions of the
shipped topology / parameter / lining / thermal files give the loader's one error type (or
a valid result), never another exception or a hang; broken bags (empty, not-a-bag,
truncated, bit-flipped) give `inspect` and `player` a clear error or a best-effort read,
never a traceback or a hang (subprocesses with a timeout). Profiles: src/clutch_driver_input/test/test_driver_input_profiles.py.
"""
import subprocess

import pytest
import yaml
from hypothesis import given, settings, strategies as st

from clutch_dynamics.friction import LiningError, load_lining
from clutch_dynamics.parameters import ParameterError, data_path, load_parameters
from clutch_dynamics.topology import TopologyError, load_topology
from clutch_thermal.parameters import ThermalParameterError, load_parameters as load_thermal

from harness import executable

FUZZ = settings(max_examples=60, deadline=2000, derandomize=True, database=None)
LOADERS = {   # name: (loader of a path, its error, a valid file to mangle)
    'topology': (load_topology, TopologyError, data_path('gkinis2019_powertrain.yaml')),
    'parameters': (load_parameters, ParameterError, data_path('gkinis2019_parameters.yaml')),
    'thermal': (load_thermal, ThermalParameterError, None),
}
LINING_CSV = 'temperature_C,sliding_speed_m_s,mu\n20,0.0,0.3\n20,1.0,0.28\n100,0.0,0.25\n100,1.0,0.22\n'


def thermal_file():
    from clutch_thermal.parameters import DEFAULT_PARAMETERS
    return DEFAULT_PARAMETERS


def valid_text(name):
    path = LOADERS[name][2] or thermal_file()
    return path.read_text()


def mangle(data, choice):
    """Replace one leaf of a YAML tree by a value of a wrong type."""
    leaves = []

    def walk(node, parent, key):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, node, k)
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, node, i)
        else:
            leaves.append((parent, key))
    walk(data, None, None)
    if leaves:
        parent, key = leaves[choice[0] % len(leaves)]
        parent[key] = choice[1]
    return data


wrong_values = st.one_of(st.none(), st.text(max_size=8), st.lists(st.integers(), max_size=3),
                         st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
                         st.sampled_from([float('nan'), float('inf'), -1e308, 0, -1, True, '1e999']))


def expect_error_or_result(loader, error, path):
    try:
        loader(path)
    except error as raised:
        assert str(raised).strip()
    # any other exception fails the test: that is the point


@pytest.mark.parametrize('name', sorted(LOADERS))
def test_loaders_give_their_one_error_on_truncated_files(name, tmp_path):
    loader, error = LOADERS[name][:2]
    text = valid_text(name)
    path = tmp_path / f'{name}.yaml'

    @FUZZ
    @given(st.integers(0, len(text)))
    def truncated(cut):
        path.write_text(text[:cut])
        expect_error_or_result(loader, error, path)

    truncated()
    with pytest.raises(error):
        loader(tmp_path / 'missing.yaml')


@pytest.mark.parametrize('name', sorted(LOADERS))
def test_loaders_give_their_one_error_on_values_of_the_wrong_type(name, tmp_path):
    loader, error = LOADERS[name][:2]
    text = valid_text(name)
    path = tmp_path / f'{name}.yaml'

    @FUZZ
    @given(st.tuples(st.integers(0, 10 ** 6), wrong_values))
    def wrong_type(choice):
        path.write_text(yaml.safe_dump(mangle(yaml.safe_load(text), choice)))
        expect_error_or_result(loader, error, path)
    wrong_type()


@pytest.mark.parametrize('name', sorted(LOADERS))
def test_loaders_give_their_one_error_on_random_bytes(name, tmp_path):
    loader, error = LOADERS[name][:2]
    path = tmp_path / f'{name}.yaml'

    @FUZZ
    @given(st.binary(max_size=400))
    def random_bytes(data):
        path.write_bytes(data)
        expect_error_or_result(loader, error, path)
    random_bytes()


def test_lining_csv_loader_gives_lining_error_on_random_and_truncated_files(tmp_path):
    path = tmp_path / 'lining.csv'

    @FUZZ
    @given(st.one_of(st.binary(max_size=300), st.integers(0, len(LINING_CSV)).map(
        lambda cut: LINING_CSV[:cut].encode()), st.text(max_size=200).map(str.encode)))
    def fuzz(data):
        path.write_bytes(data)
        expect_error_or_result(load_lining, LiningError, str(path))
    fuzz()


def broken_bags(tmp_path, good_bag):
    """name -> path of a bag directory / file that is broken in one way."""
    mcap = next(good_bag.glob('*.mcap'))
    data = mcap.read_bytes()
    bags = {}

    def make(name, content, with_metadata=True):
        bag = tmp_path / name
        bag.mkdir()
        if with_metadata:
            (bag / 'metadata.yaml').write_text((good_bag / 'metadata.yaml').read_text())
        (bag / mcap.name).write_bytes(content)
        bags[name] = bag
    make('empty', b'')
    make('not_a_bag', b'hello, this is not an MCAP file\n' * 100)
    make('truncated_half', data[:len(data) // 2], with_metadata=False)
    make('truncated_header', data[:20], with_metadata=False)
    flipped = bytearray(data)
    for i in range(len(data) // 7, len(data), len(data) // 7):
        flipped[i] ^= 0x5A
    make('bit_flipped', bytes(flipped))
    (tmp_path / 'plain.txt').write_text('not a bag at all\n')
    bags['text_file'] = tmp_path / 'plain.txt'
    bags['missing'] = tmp_path / 'does_not_exist'
    return bags


@pytest.fixture(scope='module')
def sample_bag(tmp_path_factory):
    """A small valid bag (200 clamp_load messages) written by the project's BagWriter."""
    from clutch_msgs.msg import ClampLoad
    from rclpy.serialization import serialize_message
    from clutch_bag import schemas
    from clutch_bag.bag_writer import BagWriter
    bag = tmp_path_factory.mktemp('sample') / 'bag'
    writer = BagWriter(bag, chunk_size_bytes=4096)
    channel = writer.add_topic('/clamp_load', 'clutch_msgs/msg/ClampLoad',
                               schemas.full_definition('clutch_msgs/msg/ClampLoad'), '', [],
                               schemas.installed_type_hash('clutch_msgs/msg/ClampLoad'))
    for k in range(200):
        msg = ClampLoad(clamp_load=10.0 * k, pedal_position=0.5, source_id='profile_player')
        msg.header.stamp.nanosec = k * 1_000_000
        writer.write(channel, serialize_message(msg), 1_000_000_000 + k * 1_000_000)
    writer.close()
    return bag


@pytest.mark.parametrize('verb', ['info', 'report'])
def test_inspect_on_broken_bags_is_a_clear_error_or_a_best_effort_read(verb, tmp_path, sample_bag):
    inspect = str(executable('clutch_bag', 'inspect'))
    for name, bag in broken_bags(tmp_path, sample_bag).items():
        result = subprocess.run([inspect, verb, str(bag)], capture_output=True, text=True, timeout=60)
        assert 'Traceback' not in result.stderr, (name, result.stderr)
        assert result.returncode in (0, 1, 2), (name, result.returncode, result.stderr)
        if result.returncode != 0:
            assert result.stderr.strip(), name                       # says why
        elif name not in ('empty',):
            assert result.stdout.strip(), name


@pytest.mark.ros
def test_player_on_broken_bags_exits_with_a_message_and_never_hangs(tmp_path, sample_bag):
    player = str(executable('clutch_bag', 'player'))
    for name, bag in broken_bags(tmp_path, sample_bag).items():
        result = subprocess.run([player, '--ros-args', '-p', f'bag:={bag}', '-p', 'rate:=100.0'],
                                capture_output=True, text=True, timeout=60)
        assert 'Traceback' not in result.stderr, (name, result.stderr)
        assert result.returncode == 0 or result.stderr.strip(), (name, result.returncode)
