"""The parameter table of profile_player (clutch_driver_input.profile_player), without
rclpy: the node declares it, and the scenario loader (clutch_bringup.scenario) checks the
scenario's keys that become the player's parameters against it.
"""
from clutch_common.parameters import Parameter, ParameterTable
from clutch_common.time_base import TIME_MODES

ON_SHUTDOWN = ('release', 'hold')
ON_END = ('exit', 'hold')

PARAMETERS = ParameterTable(
    Parameter('profile', 'gkinis2019_fig2', 'profile to play: a shipped profile name, a '
              '.csv/.yaml path, or a recorded bag (its clamp_load); setting it at run time loads '
              'and plays the new profile from its t = 0', read_only=False),
    Parameter('profile_source_id', '', 'a bag profile: the clamp_load source_id replayed; '
              "'' = the one the recorded dynamics node accepted (its /diagnostics; else the bag's "
              'most frequent); at run time it applies to the next profile set', read_only=False),
    Parameter('time_mode', 'realtime', "'realtime' (system-clock stamps, steady-clock deadlines) "
              "or 'lockstep' (publish ahead of /clock)", choices=TIME_MODES),
    Parameter('period_s', 0.001, "publish period and grid spacing [s] (0.001 = 1 kHz), equal to "
              "the dynamics node's period", 1e-5, 1.0),
    Parameter('lookahead_periods', 50, 'lockstep: commands published ahead of /clock [periods] '
              "(>= the dynamics node's thermal coupling period in periods, <= the QoS depth 1000)",
              1, 1000),
    Parameter('source_id', 'profile_player', 'ClampLoad.source_id of every message', read_only=False),
    Parameter('on_shutdown', 'release', "last message on stop / Ctrl-C / SIGTERM: 'release' (0 N, "
              "pedal 1) or 'hold' (the last value again)", choices=ON_SHUTDOWN, read_only=False),
    Parameter('on_end', 'exit', "when the profile has ended: 'exit' (publish the on_shutdown "
              "message at the next period, then exit 0) or 'hold' (keep publishing its last value "
              'until stopped)', choices=ON_END, read_only=False),
    Parameter('autostart', True, 'start playing at once (otherwise wait for ~/start)'),
    Parameter('wait_for_subscriber', 'dynamics_node', "the first command waits until these "
              "nodes (comma-separated; names in this node's namespace, or /fully/qualified) "
              "subscribe to clamp_load and every known subscriber has matched; '' = no node"),
    Parameter('start_settle_s', 0.3, "after those subscribers have matched, wait this long [s] "
              "before the first command where one is outside the process (the subscriber's "
              'side of a DDS match lags; in-process subscribers need no wait)', 0.0, 10.0),
)
