"""The bytes the suite publishes for a CoupledResult, topic by topic and row by row.

They come from the mappings the nodes themselves use (clutch_dynamics.dynamics_messages
for DrivelineState and ClutchContact, clutch_common.cdr for ClutchTemperatures and
/clock), so a re-simulated bag holds exactly what a lockstep run of the nodes records, and
the lockstep-equivalence tests compare bags with the offline simulation byte for byte.
"""
from clutch_common import cdr
from clutch_dynamics.dynamics_messages import SampleWriters

#: topic -> type of everything the suite's models publish (plus the controller's clamp_load)
SUITE_TOPICS = {'/clamp_load': 'clutch_msgs/msg/ClampLoad',
                '/clock': 'rosgraph_msgs/msg/Clock',
                '/driveline_state': 'clutch_msgs/msg/DrivelineState',
                '/clutch_contact': 'clutch_msgs/msg/ClutchContact',
                '/clutch_temperatures': 'clutch_msgs/msg/ClutchTemperatures'}


def expected_bytes(result):
    """{topic: [CDR bytes per row of result]} of the dynamics and thermal nodes' topics
    (/clock: the simulated time of every thermal coupling block's first row and of the
    last row, as the dynamics node publishes it in lockstep)."""
    writers = SampleWriters(result.simulator)
    stamps = [int(s) for s in result.stamp_ns]
    last, block = len(stamps) - 1, result.coupling_periods
    states, contacts = zip(*(writers.messages(row, s) for row, s in zip(result.dynamics, stamps)))
    out = {'/clock': [cdr.write_clock(s) for k, s in enumerate(stamps) if k % block == 0 or k == last],
           '/driveline_state': list(states), '/clutch_contact': list(contacts)}
    if result.network is not None:
        temperatures = cdr.ClutchTemperaturesWriter(result.network.lining)
        out['/clutch_temperatures'] = [temperatures.write(s, tuple(map(float, row)))
                                       for row, s in zip(result.thermal, stamps)]
    return out
