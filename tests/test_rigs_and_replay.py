"""Two rigs in namespaces (16.5) and a recorded log's clamp load replayed into the live
suite (16.9), through run_suite as a user runs them.

Two namespaced lockstep suites at once: each bag holds its own rig only, each equals the
offline simulation byte for byte (no cross-talk on a shared /clock), `inspect report`
reports each; a bag of both rigs is refused with one line unless --namespace picks one.
Replay: `run_suite SCENARIO --profile BAG` plays the bag's commands on the period grid:
in lockstep the new run's outputs equal the recorded ones exactly; in realtime within the
jitter of a realtime run.
"""
import subprocess

import numpy as np
import pytest

from clutch_bag.bag_reader import BagReader
from clutch_bag.engagement import collect
from clutch_dynamics.engagement_metrics import report
from clutch_bringup import coupled
from clutch_bringup import scenario as scn
from clutch_bringup.suite_messages import expected_bytes
from clutch_common import cdr
from harness import executable
from test_bringup_suite import finish, raw_messages, start_runner, write_scenario

pytestmark = pytest.mark.ros

OUTPUTS = ('driveline_state', 'clutch_contact', 'clutch_temperatures')


def inspect(*args):
    return subprocess.run([str(executable('clutch_bag', 'inspect')), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.fixture(scope='module')
def two_rigs(tmp_path_factory):
    """Two lockstep suites started together, /rig1 (new lining) and /rig2 (worn)."""
    tmp = tmp_path_factory.mktemp('rigs')
    runs = {}
    for rig, lining in (('rig1', 'new'), ('rig2', 'worn')):
        path = write_scenario(tmp, rig, duration_s=0.4, time_mode='lockstep', lining=lining)
        runs[rig] = (path, start_runner(path, rig, '--namespace', f'/{rig}', '--composed'))
    results = {}
    for rig, (path, proc) in runs.items():
        code, output = finish(proc, timeout=180)
        assert code == 0, output
        results[rig] = (path, tmp / rig)
    return results


def test_each_rig_records_its_own_suite_and_equals_the_offline_simulation(two_rigs):
    for rig, (path, bag) in two_rigs.items():
        recorded = raw_messages(bag, [f'/{rig}/{t}' for t in OUTPUTS] + [f'/{rig}/clock'])
        s = scn.load_scenario(path)
        result = coupled.simulate(scn.clamp_loads(s), **scn.driver_inputs(s), **scn.simulate_arguments(s))
        expected = expected_bytes(result)
        for topic in OUTPUTS:
            assert recorded[f'/{rig}/{topic}'] == expected[f'/{topic}'], (rig, topic)
        assert recorded[f'/{rig}/clock'], f'the simulated time of {rig} is on /{rig}/clock'
        other = 'rig2' if rig == 'rig1' else 'rig1'
        names = {m.channel.topic for m in BagReader(bag, progress=False).messages()}
        assert not [n for n in names if n.startswith(f'/{other}/')], f'{rig} recorded {other}'
        assert '/clock' not in names


def test_each_rigs_bag_holds_its_own_statuses_log_lines_and_parameter_events(two_rigs):
    """Issue 24: rig1's bag held /rig2/dynamics_node's statuses on /diagnostics, and rig2's
    log lines and parameter events. Each bag now names its own rig's nodes only, and
    `inspect info` lists them."""
    from clutch_bag import rig_nodes
    from clutch_bag.bag_reader import MessageDecoder
    decoder = MessageDecoder()
    for rig, (_, bag) in two_rigs.items():
        named = {}
        for raw in BagReader(bag, progress=False).messages(set(rig_nodes.SHARED_TOPICS)):
            for node in rig_nodes.message_nodes(raw.channel.topic, decoder.decode(raw)):
                named.setdefault(raw.channel.topic, set()).add(node)
        assert set(named) == set(rig_nodes.SHARED_TOPICS), (rig, named)
        assert all(node.startswith(f'/{rig}/') for nodes in named.values() for node in nodes), (rig, named)
        assert {f'/{rig}/dynamics_node', f'/{rig}/thermal_node', f'/{rig}/recorder'} <= named['/diagnostics']
        info = inspect('info', '--no-progress', bag)
        assert info.returncode == 0, info.stderr
        listed = info.stdout.split('Nodes (named on')[1]
        assert f'  /{rig}/dynamics_node (/diagnostics, /parameter_events, /rosout)' in listed, info.stdout
        other = 'rig2' if rig == 'rig1' else 'rig1'
        assert f'/{other}/' not in listed


def test_inspect_reports_each_rig_and_refuses_a_bag_of_both(two_rigs, tmp_path):
    for rig, (_, bag) in two_rigs.items():
        done = inspect('report', '--no-progress', '--json', bag)
        assert done.returncode == 0, done.stderr
    # a bag holding both rigs: the two recordings merged into one bag directory
    both = tmp_path / 'both'
    both.mkdir()
    for rig, (_, bag) in two_rigs.items():
        for mcap in bag.glob('*.mcap'):
            (both / f'{rig}_{mcap.name}').write_bytes(mcap.read_bytes())
    refused = inspect('report', '--no-progress', both)
    assert refused.returncode == 2 and '/rig1, /rig2' in refused.stderr and '--namespace' in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1 and 'Traceback' not in refused.stderr
    chosen = inspect('report', '--no-progress', '--json', '--namespace', '/rig2', both)
    assert chosen.returncode == 0, chosen.stderr
    single = report(collect(two_rigs['rig2'][1], progress=False))
    assert '"stick_slip_transitions": %d' % single['stick_slip_transitions'] in chosen.stdout


def test_a_recorded_lockstep_run_replayed_through_the_suite_gives_the_same_run(two_rigs, tmp_path):
    path, bag = two_rigs['rig1']
    replay_scenario = write_scenario(tmp_path, 'replay', duration_s=0.4, time_mode='lockstep',
                                     lining='new')
    code, output = finish(start_runner(replay_scenario, 'replayed', '--profile', bag), timeout=180)
    assert code == 0, output
    original = raw_messages(bag, [f'/rig1/{t}' for t in OUTPUTS])
    replayed = raw_messages(tmp_path / 'replayed', [f'/{t}' for t in OUTPUTS])
    for topic in OUTPUTS:
        assert replayed[f'/{topic}'] == original[f'/rig1/{topic}'], topic


def test_a_recorded_realtime_run_replayed_in_realtime_is_the_same_engagement(tmp_path):
    scenario = write_scenario(tmp_path, 'rt', duration_s=1.0, time_mode='realtime', composed='true')
    code, output = finish(start_runner(scenario, 'recorded'), timeout=120)
    assert code == 0, output
    code, output = finish(start_runner(scenario, 'replayed', '--profile', tmp_path / 'recorded'),
                          timeout=120)
    assert code == 0, output
    first, second = (report(collect(tmp_path / name, progress=False)) for name in ('recorded', 'replayed'))
    assert first['lockup_times_s'] and second['lockup_times_s']
    # realtime: the same commands on another period grid, a few periods of jitter
    assert abs(first['lockup_times_s'][-1] - second['lockup_times_s'][-1]) < 0.01
    assert second['friction_work_J'] == pytest.approx(first['friction_work_J'], rel=0.02)
    # the replay starts from the command the recorded run held at its t = 0 (the last one
    # stamped at or before its first driveline_state) and reaches the same peak
    recorded = BagReader(tmp_path / 'recorded', progress=False)
    origin = next(cdr.CdrReader(m.data).header_stamp_ns() for m in recorded.messages({'/driveline_state'}))
    held = [c.clamp_load for c in map(cdr.read_clamp_load, (m.data for m in recorded.messages({'/clamp_load'})))
            if c.stamp_ns <= origin][-1]
    loads = [cdr.read_clamp_load(m.data).clamp_load
             for m in BagReader(tmp_path / 'replayed', progress=False).messages({'/clamp_load'})]
    assert loads[0] == held and np.max(loads) == 10000.0
