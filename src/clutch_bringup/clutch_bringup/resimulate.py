"""resimulate: drive the models with the clamp_load of a recorded bag, under another (or
the same) configuration, and record a new bag.

The commands are the ones the recorded dynamics node took (clutch_bag.recorded_commands,
the one replay rule the profile player's bag replay follows too: the node's own input guard
over the bag's commands of the source it accepted, with their engine torque demand and
brake torque), held from their stamps on (zero-order hold), for as long as the recorded
run lasted (its last driveline_state). Offline (default): clutch_bringup.coupled.simulate
and a new bag with the topics, types and stamps the suite publishes (/clamp_load copied
from the source bag, /clock, /driveline_state, /clutch_contact, /clutch_temperatures;
stamps on the recorded run's time axis, log time = header stamp).
--through-nodes: the node suite in lockstep (run_suite) with the bag as the profile
player's profile (resimulate_nodes.py says why not clutch_bag's player).
The same bag re-simulated with the configuration it was recorded with reproduces the
recorded outputs; in lockstep exactly (tests/test_resimulate.py).

Examples:
  resimulate bags/engagement_new-20260101-120000 --lining worn
  resimulate BAG --scenario engagement_new --output bags/replayed
"""
import argparse
import dataclasses
import sys
from datetime import datetime
from pathlib import Path

from clutch_bag import qos_ros, qos_yaml, schemas
from clutch_bag.bag_writer import BagWriteError, BagWriter
from clutch_bringup import coupled
from clutch_bringup.bag_replay import ResimulationError, replay
from clutch_bringup import scenario as scn
from clutch_bringup.suite_messages import SUITE_TOPICS, expected_bytes
from clutch_common import cdr
from clutch_common.qos import SUITE_QOS as SUITE_QOS_PROFILE

#: the suite's QoS in the rosbag2 v9 form
SUITE_QOS = qos_ros.qos_to_dict(SUITE_QOS_PROFILE)


def write_bag(out, result, commands):
    """The suite's topics for a CoupledResult and the source's clamp_load (RawMessages)
    into a new bag."""
    writer = BagWriter(out)
    qos_text = qos_yaml.dump_profiles([SUITE_QOS])
    channels = {topic: writer.add_topic(topic, type_name, schemas.full_definition(type_name),
                                        qos_text, [SUITE_QOS], schemas.installed_type_hash(type_name))
                for topic, type_name in SUITE_TOPICS.items()}
    items = [(cdr.CdrReader(raw.data).header_stamp_ns(), 0, '/clamp_load', bytes(raw.data))
             for raw in commands]
    for order, (topic, messages) in enumerate(expected_bytes(result).items(), start=1):
        for stamp, data in zip(result.stamp_ns, messages):
            items.append((int(stamp), order, topic, data))
    items.sort(key=lambda item: (item[0], item[1]))
    try:
        for stamp, _, topic, data in items:
            writer.write(channels[topic], data, max(stamp, 0))
    finally:
        writer.close()
    return writer.message_count


def resimulate_offline(bag, s, out, source_id=''):
    """Re-simulate bag under scenario s into the new bag out; returns (result, messages)."""
    recorded, s, profile = replay(bag, s, source_id)
    result = coupled.simulate(coupled.profile_loads(profile, s.periods, s.period_ns),
                              **coupled.profile_driver_inputs(profile, s.periods, s.period_ns),
                              **scn.simulate_arguments(s))
    on_the_recorded_axis = dataclasses.replace(result, stamp_ns=result.stamp_ns + recorded.origin_ns)
    return result, write_bag(out, on_the_recorded_axis, recorded.messages)


def default_scenario(bag):
    """The scenario a bag was recorded with (run_suite keeps it in <bag>.run/), if known."""
    recorded = Path(str(bag).rstrip('/') + '.run') / 'scenario.yaml'
    return recorded if recorded.is_file() else None


def build_parser():
    parser = argparse.ArgumentParser(
        prog='resimulate', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', help='recorded bag (rosbag2 directory or .mcap file)')
    parser.add_argument('--scenario', help='configuration to re-simulate with (file or shipped '
                        'name); default: the one the bag was recorded with (<bag>.run/scenario.yaml)')
    parser.add_argument('--lining', help='override the lining: new | worn | CSV table | a lining state '
                        'state:0.3 (0 = new, 1 = worn)')
    parser.add_argument('--source-id', default='', help='replay the clamp_load of this source_id; '
                        'default: the one the recorded dynamics node accepted (its /diagnostics; '
                        'else the most frequent)')
    parser.add_argument('--output', help='new bag directory (default: <output_dir>/<bag name>-'
                        'resim-<lining>-<timestamp>)')
    parser.add_argument('--through-nodes', action='store_true',
                        help='run the node suite in lockstep (profile player on the held loads) '
                        'instead of offline')
    return parser


def main(args=None):
    options = build_parser().parse_args(args)
    bag = Path(options.bag)
    scenario_file = options.scenario or default_scenario(bag)
    if scenario_file is None:
        print(f'resimulate: error: {bag} has no recorded scenario ({bag}.run/scenario.yaml); '
              'give one with --scenario', file=sys.stderr)
        return 2
    try:
        s = scn.load_scenario(scenario_file, lining=options.lining)
    except scn.ScenarioError as error:
        print(f'resimulate: error: {error}', file=sys.stderr)
        return 2
    stamp = datetime.now().strftime('%Y%m%d-%H%M%S')
    lining_name = Path(s.lining).stem if s.lining.endswith('.csv') else s.lining.replace(':', '-')
    name = f'{bag.name}-resim-{lining_name}-{stamp}'
    if options.through_nodes:
        from clutch_bringup.resimulate_nodes import resimulate_through_nodes   # imports run_suite
        try:
            code, _ = resimulate_through_nodes(bag, s, options.output, name, options.source_id)
        except (ResimulationError, scn.ScenarioError) as error:
            print(f'resimulate: error: {error}', file=sys.stderr)
            return 1
        return code
    out = Path(options.output) if options.output else s.output_dir / name
    try:
        result, count = resimulate_offline(bag, s, out, options.source_id)
    except (ResimulationError, BagWriteError, scn.ScenarioError) as error:
        print(f'resimulate: error: {error}', file=sys.stderr)
        return 1
    print(f'resimulate: {bag} -> {out}: {len(result.stamp_ns) - 1} periods of '
          f'{s.period_s * 1e3:g} ms, lining {s.lining}, {count} messages', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
