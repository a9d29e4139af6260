"""resimulate --through-nodes: a bag's clamp_load through the node suite in lockstep.

The clamp load held at each period start (bag_commands.held_loads, the dynamics node's
zero-order hold) becomes a profile on the period grid (CSV next to the new bag), which the
profile player plays in lockstep; run_suite then runs and records the suite as usual.
clutch_bag's player is not used: it publishes on wall-clock timing from its first message
without waiting for subscribers, so in lockstep the first commands are lost before the
dynamics node has matched it. On the period grid the profile's
linear interpolation returns the held values exactly, so the run is exact.
"""
from pathlib import Path

import numpy as np

from clutch_bringup.bag_commands import held_loads, read_commands
from clutch_bringup.run_suite import run

NS_PER_S = 1_000_000_000


def write_profile(path, loads_N, period_ns, bag):
    """A clutch_driver_input CSV profile: the held loads at t_k = k * period (one more row
    at t_K holds the last value to the end)."""
    times_s = np.arange(len(loads_N) + 1, dtype=np.int64) * period_ns / NS_PER_S
    values = np.append(loads_N, loads_N[-1])
    rows = ''.join(f'{float(t)!r},{float(f)!r}\n' for t, f in zip(times_s, values))
    Path(path).write_text(f'# clamp load held at each period start of {bag} (resimulate)\n'
                          f'time [s],clamp_load [N]\n{rows}')


def resimulate_through_nodes(bag, s, output, name):
    """Run scenario s with the bag's clamp_load through the suite; returns (exit code, bag)."""
    commands, last_state_ns = read_commands(bag)
    if last_state_ns:
        s = s.replace(duration_s=last_state_ns / NS_PER_S)
    stamps = np.arange(s.periods, dtype=np.int64) * s.period_ns
    loads = held_loads(commands, stamps, s.controller_source_id)
    out = Path(output) if output else s.output_dir / name
    out.parent.mkdir(parents=True, exist_ok=True)
    profile = out.parent / f'{out.name}.profile.csv'
    write_profile(profile, loads, s.period_ns, bag)
    replay = s.replace(profile=str(profile), time_mode='lockstep', controller='profile_player',
                       controller_source_id='profile_player', output_dir=out.parent)
    return run(replay, out.name)
