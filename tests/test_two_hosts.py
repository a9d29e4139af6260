"""Two hosts: the clamp-load source on host A, the suite (dynamics, thermal, recorder) on
host B, a second recorder on host A, over a real (virtual) network: Linux network
namespaces on a bridge (tests/netns_rig.py, tests/two_hosts.py). Discovery is set the way
a rig sets it, from the environment only: an own ROS_DOMAIN_ID and either ROS_STATIC_PEERS
naming the other host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) or SUBNET multicast.

- lockstep across the hosts: both bags equal the offline simulation, byte for byte, also
  with host A's link cut for 2 s in the middle of the run (time stops and resumes);
- realtime at 1 kHz across the hosts with the link cut for 2 s: every period in host B's
  bag, the silence ramp to the safe clamp load, counted; the controller in charge again
  after the link is back; no NaN; host B's recorder loses nothing that reached it and names
  the gap. The timing figures are printed (benchmarks/bench_two_hosts.py measures them);
- hosts outside the rig's configuration (same domain discovering by multicast instead of
  being a listed peer; another domain naming the rig's hosts as peers) see no topic and
  cannot command the clutch, even forging the accepted source_id.
"""
import json
import math
import os
import re
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from clutch_bringup import coupled
from clutch_bringup import scenario as scn
from clutch_bringup.suite_messages import expected_bytes
from harness import ProcessGroup
from netns_rig import Rig, RigUnavailable
from test_bringup_suite import raw_messages
import two_hosts as th

pytestmark = pytest.mark.ros

MODEL_TOPICS = ('/clock', '/driveline_state', '/clutch_contact', '/clutch_temperatures')
HERE = Path(__file__).resolve().parent
CUT_S = 2.0
REALTIME_S = 10.0
CUT_AT_S = 3.0                  # realtime: after the player's first command
OUTSIDER_LOAD_N = 11999.0       # tests/two_hosts_outsider.py: what an outsider commands


@pytest.fixture(scope='module')
def rig():
    try:
        rig = Rig()
    except RigUnavailable as missing:
        pytest.fail(f'the two-host tests need network namespaces: {missing}')
    with rig:
        for name in ('a', 'b', 'c'):
            rig.add_host(name)
        yield rig


def lockstep_across_hosts(rig, tmp_path, duration_s, env_of, cut=False):
    """The lockstep suite on host b, its clamp load from host a; (bags, cut times or None)."""
    a, b = rig.hosts['a'], rig.hosts['b']
    # host A's recorder too must see t = 0 (its subscriptions to host B's topics come after
    # discovery over the link): the dynamics node waits for it, named in the scenario
    path = th.write_scenario(tmp_path, 'lockstep', profile='gkinis2019_fig2', lining='new',
                             time_mode='lockstep', duration_s=duration_s,
                             dynamics={'wait_for_subscribers': 'recorder,thermal_node,recorder_a'})
    processes = ProcessGroup(tmp_path)
    try:
        suite = th.start_suite(processes, b, path, 'run', env_of(b, a))
        player, recorder_a = th.start_source(processes, a, tmp_path / 'bag_a', env_of(a, b),
                                             profile='gkinis2019_fig2', time_mode='lockstep')
        cut_times = None
        if cut:     # a moment after host B's t = 0
            th.wait_for_log(tmp_path / 'run.run' / 'composed_suite.log', 'publishing the '
                            'initial state at t = 0', suite)
            time.sleep(0.2)
            cut_times = th.cut_link(a, CUT_S)
        assert th.wait_exit(processes, suite) == 0, processes.output(suite)
        th.stop(processes, player, recorder_a)
    finally:
        processes.close()
    s = scn.load_scenario(path)
    expected = expected_bytes(coupled.simulate(scn.clamp_loads(s), **scn.simulate_arguments(s)))
    return (tmp_path / 'run', tmp_path / 'bag_a'), expected, cut_times


def test_lockstep_across_two_hosts_equals_the_offline_simulation(rig, tmp_path):
    """Multicast discovery on the rig's subnet (SUBNET): both bags are the offline run's."""
    bags, expected, _ = lockstep_across_hosts(rig, tmp_path, 0.3, lambda host, other: th.SUBNET)
    for bag in bags:
        recorded = raw_messages(bag, MODEL_TOPICS)
        for topic in MODEL_TOPICS:
            assert recorded[topic] == expected[topic], f'{bag.name}: {topic}'


def test_lockstep_waits_through_a_cut_link_and_still_equals_the_offline_simulation(rig, tmp_path):
    """Static peers; host A's link down for 2 s in the middle of the run: time stops on
    host B (no clamp_load), resumes when the link is back, and both bags are exact."""
    bags, expected, (cut, restored) = lockstep_across_hosts(rig, tmp_path, 10.0, th.static_peers,
                                                            cut=True)
    for bag in bags:
        recorded = raw_messages(bag, MODEL_TOPICS)
        for topic in MODEL_TOPICS:
            assert recorded[topic] == expected[topic], f'{bag.name}: {topic}'
    # the cut came in the middle of the run: host B recorded periods before and after it
    times = [log_ns for log_ns, _ in th.contacts(bags[0])]
    assert times[0] < cut and times[-1] > restored
    assert max(np.diff(times)) > 0.75 * CUT_S * 1e9, 'lockstep time went on without the link'


# ---- realtime ---------------------------------------------------------------------------
@pytest.fixture(scope='module')
def realtime_run(rig, tmp_path_factory):
    """Realtime at 1 kHz across hosts a and b (static peers), host A's link cut for CUT_S,
    and two outsiders on host c; what the tests look at."""
    a, b, c = (rig.hosts[name] for name in 'abc')
    tmp = tmp_path_factory.mktemp('realtime')
    profile = th.write_ramp_profile(tmp)
    path = th.write_scenario(tmp, 'realtime', profile=profile, lining='new',
                             time_mode='realtime', duration_s=REALTIME_S)
    domain = int(os.environ['ROS_DOMAIN_ID'])
    outsiders = {   # same domain, multicast discovery: not one of the listed peers
                 'multicast': th.SUBNET,
                 # another domain, naming the rig's hosts as its peers
                 'other domain': {**th.static_peers(a, b), 'ROS_DOMAIN_ID': str(domain % 101 + 1)}}
    processes = ProcessGroup(tmp)
    try:
        suite = th.start_suite(processes, b, path, 'run', th.static_peers(a))
        player, recorder_a = th.start_source(
            processes, a, tmp / 'bag_a', th.static_peers(b),
            recorder_include='/clamp_load|/clutch_contact|/diagnostics',
            profile=profile, time_mode='realtime')
        outsider_procs = {
            name: processes.spawn(f'outsider-{name.replace(" ", "_")}', c.argv(
                sys.executable, HERE / 'two_hosts_outsider.py', REALTIME_S + 8,
                OUTSIDER_LOAD_N), env=env)
            for name, env in outsiders.items()}
        processes.wait_for_output(player, 'publishing')
        time.sleep(CUT_AT_S)
        cut, restored = th.cut_link(a, CUT_S)
        assert th.wait_exit(processes, suite) == 0, processes.output(suite)
        th.stop(processes, player, recorder_a)
        seen = {}
        for name, proc in outsider_procs.items():
            assert th.wait_exit(processes, proc, 30.0) == 0, processes.output(proc)
            seen[name] = json.loads(processes.output(proc).strip().splitlines()[-1])
        suite_output = processes.output(suite)
    finally:
        processes.close()
    bag_b, bag_a = tmp / 'run', tmp / 'bag_a'
    return {'bag_b': bag_b, 'bag_a': bag_a, 'cut': cut, 'restored': restored,
            'suite_output': suite_output, 'outsiders': seen,
            'recorder_log': (tmp / 'run.run' / 'composed_suite.log').read_text(),
            'contacts_b': th.contacts(bag_b), 'contacts_a': th.contacts(bag_a),
            'sent': th.commands(bag_a), 'commands_b': th.commands(bag_b),
            'diagnostics': th.last_dynamics_diagnostics(bag_b)}


def test_realtime_across_two_hosts_records_every_period_and_its_timing(realtime_run):
    """Every period is in host B's bag and every contact names a command the controller
    sent; the figures (on time at both recorders, command stamp to clutch_contact) printed."""
    run = realtime_run
    received_b, received_a, sent = run['contacts_b'], run['contacts_a'], run['sent']
    assert len(received_b) == round(REALTIME_S * 1000) + 1, run['suite_output']
    values = {command.clamp_load for _, command in sent}
    assert all(c.field('clamp_load') in values or c.field('clamp_load') == 0.0
               for _, c in received_b if c.stamp_ns < run['cut']), 'a load nobody commanded'
    at_b = th.command_latency_ms(received_b, sent, run['cut'])
    at_a = th.command_latency_ms(received_a, sent, run['cut'])
    assert len(at_b) > 0.8 * CUT_AT_S * 1000 and min(at_b) > 0
    print('\ntwo hosts, realtime 1 kHz (test run, link cut excluded): ' + th.timing_summary(
        {'host B': th.lateness_ms(received_b, end_ns=run['cut']),
         'host A': th.lateness_ms(received_a, end_ns=run['cut'])},
        {'host B': at_b, 'host A': at_a}))


def test_a_cut_link_ramps_to_the_safe_load_counts_the_silence_and_the_controller_returns(realtime_run):
    run = realtime_run
    cut, restored = run['cut'], run['restored']
    received = [c for _, c in run['contacts_b']]
    loads = np.array([c.field('clamp_load') for c in received])
    stamps = np.array([c.stamp_ns for c in received])
    assert all(math.isfinite(v) for c in received for v in c.values), 'a NaN or inf published'
    # the silence: after input_timeout_s (0.1 s) the load ramps (20 kN/s, never a step) to 0 N
    # (up to the last 0.1 s before the link's return: a period stamped just before it may be
    # computed a few ms late, after it, with a command the link then delivered)
    during = (stamps > cut + 0.5e9) & (stamps < restored - 0.1e9)
    loaded = stamps[during][loads[during] != 0.0]
    assert during.any() and not loaded.size, (
        f'not at the safe clamp load: {loaded.size} contacts loaded, from '
        f'{(loaded[0] - cut) / 1e9 if loaded.size else 0:.3f} s after the cut '
        f'(restored {(restored - cut) / 1e9:.3f} s after it)')
    ramp = (stamps > cut) & (stamps < cut + 0.5e9)
    assert np.diff(loads[ramp]).min() >= -20.0 - 1e-6, 'the load stepped down'
    diagnostics = run['diagnostics']
    assert int(diagnostics['clamp_load silences']) >= 1
    assert float(diagnostics['longest clamp_load silence [s]']) >= 0.9 * CUT_S
    # the controller is in charge again (the link's return delivers what the writer kept:
    # the last 10 000 commands; those older than stale_timeout_s are rejected, and the rest
    # apply in order): soon, and in the last second on its newest commands
    back_s = th.back_in_charge_s(run['contacts_b'], run['sent'], restored)
    assert back_s is not None and back_s < REALTIME_S - CUT_AT_S - CUT_S - 1.0
    print(f'\ntwo hosts, realtime: the controller in charge again {back_s:.3f} s after the '
          f"link's return; longest silence {diagnostics['longest clamp_load silence [s]']} s, "
          f"{diagnostics['clamp_load stale']} stale commands rejected")
    # the controller is in charge again: the last second's contacts use its newest commands
    stamp_of = th.command_stamps(run['sent'])
    last = [c for c in received if c.stamp_ns > stamps[-1] - 1e9]
    lag_ms = [(c.stamp_ns - stamp_of[c.field('clamp_load')]) / 1e6 for c in last]
    assert 0 <= min(lag_ms) and max(lag_ms) <= 50, 'not the controller\'s commands'


def test_host_b_records_every_command_the_cut_link_delayed(realtime_run):
    """The player's writer keeps 10 000 commands (10 s), more than the cut's 2 s: at the
    link's return host B gets every command sent while it was down, late and with its own
    stamp, and its recorder loses none (with a history of 1000 it counted the gap missing)."""
    run = realtime_run
    log = run['recorder_log']
    summary = re.search(r'written (\d+), lost (\d+) \(write failures (\d+), missing from the '
                        r'period grid (\d+)(?: \(([^)]*)\))?', log)
    assert summary, log
    written, lost, write_failures, missing, where = summary.groups()
    assert (int(write_failures), int(missing), int(lost)) == (0, 0, 0), log
    log_times = np.array([log_time for log_time, _ in run['commands_b']])
    stamps = np.array([command.stamp_ns for _, command in run['commands_b']])
    inside = (stamps > run['cut'] + 0.1e9) & (stamps < run['restored'] - 0.1e9)
    assert inside.any() and log_times[inside].min() >= run['restored'] - 0.1e9
    assert (stamps > run['restored']).any()


def test_hosts_outside_the_rig_see_no_topic_and_cannot_command_the_clutch(realtime_run):
    run = realtime_run
    for name, seen in run['outsiders'].items():
        assert seen['sent'] > 100, name
        assert seen['received'] == {'driveline_state': 0, 'clutch_contact': 0}, name
        assert seen['publishers_seen'] == {'driveline_state': 0, 'clutch_contact': 0}, name
        assert seen['clamp_load_subscribers'] == 0, name
    bag_b_loads = [command.clamp_load for _, command in run['commands_b']]
    assert OUTSIDER_LOAD_N not in bag_b_loads
    assert max(c.field('clamp_load') for _, c in run['contacts_b']) < OUTSIDER_LOAD_N
