"""resimulate --through-nodes: a bag's clamp_load through the node suite in lockstep.

The bag is the profile player's profile: the player plays the commands the recorded dynamics
node took (clutch_bag.recorded_commands, the rule of resimulate's offline path too), with
their engine torque demand and brake torque, on the period grid from the live t = 0; run_suite
runs and records the suite as usual, for as long as the recorded run lasted. clutch_bag's
player is not used: it publishes on wall-clock timing from its first message without
waiting for subscribers, so in lockstep the first commands are lost before the dynamics
node has matched it.
"""
from pathlib import Path

from clutch_bringup.bag_replay import replay
from clutch_bringup.run_suite import run


def resimulate_through_nodes(bag, s, output, name, source_id=''):
    """Run scenario s with the bag's commands of source_id ('' = as the recorded dynamics node
    accepted) through the suite; returns (exit code, bag)."""
    _, s, _ = replay(bag, s, source_id)       # the recorded duration, and a bad bag said here
    out = Path(output) if output else s.output_dir / name
    out.parent.mkdir(parents=True, exist_ok=True)
    replayed = s.replace(profile=str(Path(bag).absolute()), profile_source_id=source_id,
                         time_mode='lockstep', controller='profile_player',
                         controller_source_id='profile_player', output_dir=out.parent)
    return run(replayed, out.name)
