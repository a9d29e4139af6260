"""The parameter table of dynamics_node (clutch_dynamics.dynamics_node), without rclpy:
the node declares it, and the scenario loader (clutch_bringup.scenario) checks a scenario's
dynamics block against it and hands its physics to the offline simulation too.
"""
from clutch_common import realtime
from clutch_common.fast_dds_profile import SHM_FIRST_SEND_WAIT_S
from clutch_common.parameters import Parameter, ParameterTable
from clutch_common.time_base import THERMAL_COUPLING_PERIOD_S, TIME_MODES

#: physics overrides exposed as parameters (DrivelineParameters fields); their defaults are
#: the values of parameters_file
PHYSICS = {
    'engine_mean_torque_Nm': ('Mean engine torque T_m [N m] (Eq. 29) demanded while '
                              'ClampLoad.engine_torque_commanded is false', -2000.0, 2000.0),
    'initial_engine_speed_rad_s': ('Engine speed at clutch actuation [rad/s]', 0.0, 1000.0),
    'max_clamp_load_N': ('Largest clamp load [N]; larger commands are clamped to it', 1.0, 1e6),
    'max_brake_torque_Nm': ('Largest service brake torque at the wheels [N m]; larger '
                            'ClampLoad.brake_torque is clamped to it', 0.0, 1e6),
    'vehicle_mass_kg': ('Vehicle mass m_v [kg] (Eq. 26)', 1.0, 1e5),
    'grade_rad': ('Road grade delta [rad] (Eq. 27)', -0.5, 0.5),
    'step_s': ('Inner integration step [s], at most the period; 0 = the model\'s step: the '
               'largest step that divides the period within 0.8 of the method\'s stability '
               'limit with every decaying mode\'s amplification within 0.1 of its exact decay, '
               'from the eigenvalues of the linearised driveline (clutch_dynamics.stability.'
               'model_step; printed at start)', 0.0, 1.0),
}
#: --help's default of the physics parameters whose default is not only the file's value
PHYSICS_DEFAULT_TEXT = {
    'step_s': 'from parameters_file; the shipped file: 0, the model\'s step, 1/6 ms = '
              '0.000166667 s for the paper\'s driveline with dop853 at 1 kHz',
}

PARAMETERS = ParameterTable(
    Parameter('lining', 'new', "lining: 'new' / 'worn' (Table 1), a lining state between them "
              "('state:0.3', 0 = new, 1 = worn) or the path of a CSV table "
              '(temperature [degC],sliding_speed [m/s],friction_coefficient [-])'),
    Parameter('topology_file', '', "driveline topology YAML; '' = the paper's powertrain"),
    Parameter('parameters_file', '', "driveline parameter YAML; '' = the paper's "
              '(gkinis2019_parameters.yaml)'),
    Parameter('time_mode', 'realtime', 'realtime: periods on the wall clock, stamps on the '
              'system clock (HIL); lockstep: a period when its inputs are there, simulated '
              'time on /clock (deterministic)', choices=TIME_MODES),
    Parameter('publish_rate_hz', 1000.0, 'periods per second [Hz]: the time grid', 1.0, 100000.0),
    Parameter('thermal_coupling_period_s', THERMAL_COUPLING_PERIOD_S, 'the lining temperature is held over blocks '
              'of this many seconds, a whole number of periods (0 = one period); lockstep '
              "waits for the temperature stamped at each block's start. 10 ms changes the "
              "paper's engagement by < 0.1 % (judder) and < 1e-4 degC against one period, and "
              'runs lockstep faster', 0.0, 10.0),
    Parameter('duration_s', 0.0, 'simulated time to run [s], then the final state and exit 0; '
              '0 = until stopped', 0.0, 1e9),
    Parameter('thermal_coupling', True, 'use clutch_temperatures for mu(T) (off: the lining '
              'stays at default_lining_temperature_C)'),
    Parameter('default_lining_temperature_C', 20.0, 'lining temperature for mu(T) [degC] without '
              'clutch_temperatures', -60.0, 400.0),
    Parameter('temperature_timeout_s', 0.5, 'use the default temperature after this silence of '
              'clutch_temperatures [s] (realtime: wall clock; lockstep: simulated, once '
              'thermal_wait_timeout_s has expired)', 1e-3, 3600.0, read_only=False),
    Parameter('thermal_wait_timeout_s', 2.0, 'lockstep: wait at most this long [s, wall] for the '
              "temperature of a block's start, then go on without the thermal node until it "
              'answers again', 1e-3, 3600.0, read_only=False),
    Parameter('max_catch_up_periods', 10, 'realtime: extra periods computed per tick when behind '
              'the wall clock', 0, 1000, read_only=False),
    Parameter('peer_timeout_s', 30.0, 'lockstep: wait this long [s, wall] for the clamp_load '
              'publisher (and the thermal node), and for every known output subscriber to match',
              0.1, 3600.0),
    Parameter('start_wait_s', 10.0, 'realtime: wait at most this long [s, wall] before t = 0 until '
              'driveline_state and clutch_contact have subscribers and every one the graph knows '
              'of (and every node of wait_for_subscribers) has matched', 0.0, 600.0),
    # 1.5 s: half a second beyond the wait of a peer's first send in Fast DDS's port health
    # check (clutch_common.fast_dds_profile); with 0.5 s a subscriber started with a lockstep
    # node missed t = 0 once in 2 to 9 starts, with 1.5 s in none of 39
    # (tests/test_dynamics_node.py's t = 0 start, repeated)
    Parameter('start_settle_s', SHM_FIRST_SEND_WAIT_S + 0.5, 'once they have matched, wait this long more [s, wall] where '
              "a subscriber outside the process has: the subscriber's side of a DDS match lags "
              "the publisher's (up to a second on shared memory), and what is sent meanwhile is "
              'lost to it (in-process subscribers need no wait)', 0.0, 10.0),
    Parameter('wait_for_subscribers', '', 'comma-separated node names (e.g. recorder) that must '
              'subscribe to the outputs before t = 0, in both modes (bounded by start_wait_s / '
              "peer_timeout_s); '' = none"),
    Parameter('controller_wait_s', 10.0, 'realtime: wait at most this long [s, wall] for the first '
              'clamp_load of accepted_source_id, whose stamp is t = 0; then start with the clutch '
              'open (WARN); 0 = start at once', 0.0, 3600.0),
    Parameter('realtime_priority', realtime.DEFAULT_PRIORITY, 'realtime: SCHED_FIFO priority '
              "(1..98) of the node's thread (not the middleware's) and locked memory, where the "
              'process may have them '
              '(else one WARN and the normal scheduler); 0 = the normal scheduler', 0, 98),
    Parameter('accepted_source_id', 'profile_player', "the only ClampLoad.source_id taken; '' = "
              'any; change at run time to hand control over', read_only=False),
    Parameter('stale_timeout_s', 1.0, 'reject clamp_load stamped more than this before the '
              'current time [s]', 1e-6, 1e6, read_only=False),
    Parameter('future_tolerance_s', 1.0, 'reject clamp_load stamped more than this after the '
              "current time [s] (>= the player's look-ahead)", 1e-6, 1e6, read_only=False),
    Parameter('input_timeout_s', 0.1, 'realtime: after this silence of clamp_load [s] ramp to '
              'safe_clamp_load_N and close the throttle (engine demand -engine_motoring_torque_Nm: '
              'the idle governor holds idle; the brake torque holds)', 1e-3, 1e6, read_only=False),
    Parameter('safe_clamp_load_N', 0.0, 'clamp load ramped to on silence [N] (0 = open the clutch)',
              0.0, 1e6, read_only=False),
    Parameter('safe_ramp_rate_N_s', 20000.0, 'rate of the silence ramp [N/s]', 1e-3, 1e9,
              read_only=False),
    *(Parameter(name, 0.0, text, low, high,
                default_text=PHYSICS_DEFAULT_TEXT.get(name, 'from parameters_file'))
      for name, (text, low, high) in PHYSICS.items()),
    Parameter('damping_model', 'printed', "'printed' (Table A3 c) or 'proportional' (c = beta k, "
              'Eqs. 21-23)', choices=('printed', 'proportional'), default_text='from parameters_file'),
    Parameter('integration_method', 'dop853', "'dop853' (8th order, fixed step) or 'rk4' (the "
              "paper's, Section 5)", choices=('dop853', 'rk4'), default_text='from parameters_file'),
)
#: parameters whose defaults are the values of parameters_file: the DrivelineParameters
#: overrides the node passes to DrivelineSimulator.from_config (the physics; the offline
#: simulation takes the same, clutch_bringup.scenario)
FILE_DEFAULTS = (*PHYSICS, 'damping_model', 'integration_method')
