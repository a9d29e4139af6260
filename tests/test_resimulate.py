"""resimulate: the clamp_load of a recorded bag drives the models again.

Same configuration as recorded => the recorded outputs, byte for byte (lockstep); another
lining => a different engagement from the same commands; zero-order hold semantics.
"""
import subprocess

import numpy as np
import pytest

from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_bringup.bag_commands import ResimulationError, held_loads
from conftest import executable
from test_bringup_suite import run_complete

MODEL_TOPICS = {'/clock', '/driveline_state', '/clutch_contact', '/clutch_temperatures',
                '/clamp_load'}


def raw_messages(bag):
    out = {}
    for m in BagReader(bag, progress=False).messages(MODEL_TOPICS):
        out.setdefault(m.channel.topic, []).append(m.data)
    return out


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """A 0.3 s lockstep bag recorded by run_suite (new lining)."""
    tmp = tmp_path_factory.mktemp('recorded')
    path = tmp / 'short.yaml'
    path.write_text(f'scenario:\n  duration_s: 0.3\n  output_dir: {tmp}\n')
    bag, _ = run_complete(path, 'rec')
    return bag


def run_resimulate(*args):
    return subprocess.run([str(executable('clutch_bringup', 'resimulate')), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_same_configuration_reproduces_the_recording_exactly(recorded, tmp_path):
    done = run_resimulate(recorded, '--output', tmp_path / 'again')
    assert done.returncode == 0, done.stderr
    original, again = raw_messages(recorded), raw_messages(tmp_path / 'again')
    for topic in MODEL_TOPICS:
        assert original[topic] and original[topic] == again[topic], topic


def test_through_the_nodes_reproduces_the_recorded_outputs_exactly(recorded, tmp_path):
    bag = tmp_path / 'nodes'
    done = run_resimulate(recorded, '--through-nodes', '--output', bag)
    assert done.returncode == 0, done.stderr
    original, again = raw_messages(recorded), raw_messages(bag)
    for topic in MODEL_TOPICS - {'/clamp_load'}:
        assert original[topic] and original[topic] == again[topic], topic


def test_worn_lining_changes_the_engagement_from_the_same_commands(recorded, tmp_path):
    done = run_resimulate(recorded, '--lining', 'worn', '--output', tmp_path / 'worn')
    assert done.returncode == 0, done.stderr
    original, worn = raw_messages(recorded), raw_messages(tmp_path / 'worn')
    assert original['/clamp_load'] == worn['/clamp_load']
    decoder = MessageDecoder()
    linings = {decoder.decode(m).lining
               for m in BagReader(tmp_path / 'worn', progress=False).messages({'/clutch_contact'})}
    assert linings == {'worn'}
    assert original['/driveline_state'][-1] != worn['/driveline_state'][-1]


def test_held_loads_is_the_dynamics_nodes_zero_order_hold():
    commands = [(1_000, 10.0, 'p', None), (3_000, 30.0, 'p', None), (2_000, 99.0, 'other', None),
                (3_000, float('nan'), 'p', None), (4_000, -1.0, 'p', None)]
    loads = held_loads(commands, [0, 1_000, 2_500, 3_000, 5_000], 'p')
    np.testing.assert_array_equal(loads, [0.0, 10.0, 10.0, 30.0, 30.0])
    with pytest.raises(ResimulationError, match="source 'nobody'"):
        held_loads(commands, [0], 'nobody')


def test_bad_input_gets_a_message_not_a_traceback(tmp_path):
    done = run_resimulate(tmp_path / 'missing', '--scenario', 'short_test',
                          '--output', tmp_path / 'out')
    assert done.returncode == 1
    assert 'no such file' in done.stderr and 'Traceback' not in done.stderr
    done = run_resimulate(tmp_path / 'missing')
    assert done.returncode == 2 and 'give one with --scenario' in done.stderr
