"""Scenario files: one YAML description of a run, mapped onto every node and onto the
offline coupled simulation (the one source of truth for both).

A scenario file (see share/clutch_bringup/config/*.yaml)::

    scenario:
      description: the paper's engagement, new lining
      lining: new                  # new | worn (Table 1) | a lining state in [0, 1] (0.3 or
                                   # state:0.3; Table 1 and A2 interpolated) | a CSV table
      profile: gkinis2019_fig2     # shipped profile name, a .csv/.yaml path, or a recorded
                                   # bag (its clamp_load commands replayed)
      profile_source_id: ''        # a bag profile: the clamp_load source replayed ('' = the
                                   # one the recorded dynamics node accepted)
      time_mode: lockstep          # lockstep (deterministic) | realtime (wall clock, HIL)
      duration_s: 1.0              # simulated time [s]
      publish_rate_hz: 1000.0      # periods per second [Hz] (the period grid of every node)
      lookahead_periods: 50        # profile player, lockstep: commands ahead of /clock
                                   # (>= the thermal coupling period in periods)
      output_dir: bags             # bags go to <output_dir>/<name>-<timestamp>/ (relative
                                   # to the working directory, like ros2 bag record)
      controller: profile_player   # profile_player | external (your own clamp_load publisher)
      controller_source_id: profile_player   # ClampLoad.source_id accepted ('' = any)
      thermal_coupling: true       # temperature -> mu(T) feedback
      thermal_coupling_period_s: 0.01    # the temperature is held over blocks this long
                                         # [s], whole periods; 0 = one period
      composed: true               # every node in one process (composed_suite); false:
                                   # a process per node (4x slower in lockstep)
      foxglove: false              # also the Foxglove bridge (ws://127.0.0.1:8765, live view)
      foxglove_port: 8765          # its TCP port (0: any free one, in its log and run_suite's)
      namespace: ''                # ROS namespace of the rig ('' = the root), e.g. /rig1
      lining_temperature_C: 20.0   # mu(T) temperature while thermal_coupling is off [degC]
      dynamics: {engine_mean_torque_Nm: 250.0}   # dynamics_node parameters
      thermal: {ambient_temperature_C: 20.0}     # thermal_node parameters
      recorder: {compression: none}              # recorder parameters; a shift-long
                                   # session splits its bag: max_bag_duration_s: 600

A block takes every parameter of its node's own table (clutch_dynamics.node_parameters,
clutch_thermal.node_parameters, clutch_bag.recorder_parameters) but those the keys above
set (BLOCKS), checked as the node checks it: its type (an integer for a float is that
float), range and choices. The dynamics' physics (the model files and the parameters that
parameters_file gives the defaults of, DrivelineParameters) and the thermal node's
NETWORK_OVERRIDES and parameters_file reach the offline simulation too; the other
parameters (start, real-time scheduling, input guard, recording) change how a node runs,
not what the run computes, and reach the nodes only. Some of those the mapping gives
defaults of its own (wait_for_subscribers, the recorder's discovery_period_s), which the
block replaces. The keys above that are a node's
parameter take its range (profile_player's for lookahead_periods, dynamics_node's for the
others) but duration_s: a scenario's run ends (the node's 0 runs until stopped).

Relative paths of input files (profile, lining CSV, parameter files) are relative to the
scenario file; output_dir is relative to the working directory.
Every problem raises ScenarioError naming the file, the key and what is wrong.
"""
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from clutch_bag.recorder_parameters import PARAMETERS as RECORDER_TABLE
from clutch_common import yaml_cache
from clutch_common.lining_state import LiningStateError, lining_state, lining_state_name
from clutch_common.time_base import THERMAL_COUPLING_PERIOD_S, TIME_MODES, Period
from clutch_driver_input.node_parameters import PARAMETERS as PLAYER_TABLE
from clutch_dynamics.node_parameters import FILE_DEFAULTS as DRIVELINE_OVERRIDES
from clutch_dynamics.node_parameters import PARAMETERS as DYNAMICS_TABLE
from clutch_thermal.node_parameters import NETWORK_OVERRIDES
from clutch_thermal.node_parameters import PARAMETERS as THERMAL_TABLE

NAMESPACE = re.compile(r'(/?[A-Za-z][A-Za-z0-9_]*)*/?')
CONTROLLERS = ('profile_player', 'external')
LININGS = ('new', 'worn')
#: the node parameter blocks: key -> (node, its parameter table, the parameters that the
#: scenario's top-level keys set, which the block cannot); the block takes all others
BLOCKS = {
    'dynamics': ('dynamics_node', DYNAMICS_TABLE,
                 ('lining', 'time_mode', 'publish_rate_hz', 'duration_s', 'thermal_coupling',
                  'thermal_coupling_period_s', 'default_lining_temperature_C',
                  'accepted_source_id', 'peer_timeout_s')),
    'thermal': ('thermal_node', THERMAL_TABLE, ('lining', 'period_s')),
    'recorder': ('recorder', RECORDER_TABLE, ('output',)),
}
#: the dynamics block's model files (relative to the scenario file), which the offline
#: simulation loads too, with the block's DRIVELINE_OVERRIDES
DYNAMICS_FILE_KEYS = ('topology_file', 'parameters_file')
#: the thermal node's defaults of the ThermalParameters overrides it always passes (the
#: offline run must pass the same)
THERMAL_DEFAULTS = {name: THERMAL_TABLE[name].default for name in NETWORK_OVERRIDES}
TOP_KEYS = ('description', 'lining', 'profile', 'profile_source_id', 'time_mode', 'duration_s', 'publish_rate_hz',
            'lookahead_periods', 'output_dir', 'controller', 'controller_source_id',
            'thermal_coupling', 'thermal_coupling_period_s', 'lining_temperature_C',
            'peer_timeout_s', 'composed', 'foxglove', 'foxglove_port', 'namespace', 'dynamics',
            'thermal', 'recorder')
#: overrides that change what a run is, named in its bag's name (run_label)
LABEL_KEYS = ('lining', 'time_mode', 'controller', 'profile', 'namespace')
#: where shipped scenarios live inside the package (installed to share/clutch_bringup/config)
SOURCE_CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'


class ScenarioError(ValueError):
    """A scenario that cannot be run; str() is one line: file, key, problem."""

    def __init__(self, path, key, problem):
        self.path, self.key, self.problem = path, key, problem
        where = f'{path}: {key}: ' if key else f'{path}: '
        super().__init__(where + problem)


@dataclass
class Scenario:
    """A loaded, validated scenario (module doc); paths are absolute."""

    name: str
    path: Path
    description: str = ''
    lining: str = 'new'
    profile: str = 'gkinis2019_fig2'
    profile_source_id: str = ''       # a bag profile: the source replayed ('' = as recorded)
    time_mode: str = 'lockstep'
    duration_s: float = 1.0
    publish_rate_hz: float = DYNAMICS_TABLE['publish_rate_hz'].default
    lookahead_periods: int = PLAYER_TABLE['lookahead_periods'].default
    output_dir: Path = Path('bags')
    controller: str = 'profile_player'
    controller_source_id: str = 'profile_player'
    thermal_coupling: bool = True
    thermal_coupling_period_s: float = THERMAL_COUPLING_PERIOD_S
    lining_temperature_C: float = DYNAMICS_TABLE['default_lining_temperature_C'].default
    peer_timeout_s: float = 60.0
    composed: bool = True
    foxglove: bool = False           # also run the Foxglove bridge (clutch_bag foxglove_bridge)
    foxglove_port: int = 8765        # the bridge's TCP port (0: any free one)
    namespace: str = ''              # ROS namespace of every node ('' = the root)
    overrides: dict = field(default_factory=dict)   # what was changed from the file
    dynamics: dict = field(default_factory=dict)
    thermal: dict = field(default_factory=dict)
    recorder: dict = field(default_factory=dict)

    @property
    def period(self):
        """The period of the time grid (clutch_common.time_base.Period)."""
        return Period.from_rate(self.publish_rate_hz)

    @property
    def period_ns(self):
        return self.period.ns

    @property
    def period_s(self):
        return self.period.s

    @property
    def coupling_periods(self):
        """The thermal coupling period in publish periods (0 s: one)."""
        return self.period.whole_periods(self.thermal_coupling_period_s)

    @property
    def periods(self):
        """Number of periods the dynamics node computes (it stops at t >= duration_s)."""
        return self.period.periods_in(self.duration_s)

    def replace(self, **changes):
        """A copy with some fields changed (e.g. lining='worn'), validated again."""
        values = {**self.__dict__, **changes}
        return validate(Scenario(**values))


def shipped_scenarios():
    """Names of the scenario files shipped with clutch_bringup."""
    return sorted(p.stem for p in config_dir().glob('*.yaml'))


def config_dir():
    """share/clutch_bringup/config when installed, else the source tree's config/."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            return Path(get_package_share_directory('clutch_bringup')) / 'config'
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    return SOURCE_CONFIG_DIR


def resolve(name_or_path):
    """Path of a scenario given as a file path or a shipped name ('engagement_new')."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        return path
    shipped = config_dir() / f'{name_or_path}.yaml'
    if shipped.is_file():
        return shipped
    raise ScenarioError(name_or_path, '', 'no such file and no shipped scenario of that name '
                        f"(shipped: {', '.join(shipped_scenarios())})")


def read_section(path, section, error):
    """The mapping under the top-level key `section` of the YAML file path; every problem
    raises error(path, key, problem) with a one-line problem (the YAML error's line)."""
    try:
        data = yaml_cache.read(path)
    except yaml_cache.YamlFileError as exc:
        raise error(path, '', exc.problem) from None
    if not isinstance(data, dict) or not isinstance(data.get(section), dict):
        raise error(path, section, f'the file must hold a mapping under the top-level key "{section}"')
    return dict(data[section])


def load_scenario(name_or_path, **changes):
    """Read and validate a scenario file (or shipped name); changes override its keys."""
    path = resolve(name_or_path).resolve()
    values = read_section(path, 'scenario', ScenarioError)
    unknown = sorted(set(values) - set(TOP_KEYS))
    if unknown:
        raise ScenarioError(path, unknown[0], f"unknown key (known: {', '.join(TOP_KEYS)})")
    overrides = {k: v for k, v in changes.items() if v is not None}
    values.update(overrides)
    scenario = Scenario(name=path.stem, path=path, **values, overrides=overrides)
    return validate(scenario)


def _number(path, key, value, low, high, integer=False, whose=''):
    kind = int if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kind) or not math.isfinite(value):
        raise ScenarioError(path, key, f"must be {'an integer' if integer else 'a number'}, got {value!r}")
    if low is not None and not low <= value <= high:
        whose = f' ({whose})' if whose else ''
        raise ScenarioError(path, key, f'must be in [{low}, {high}]{whose}, got {value!r}')
    return value


def _parameter(path, key, value, node, parameter):
    """value as the node's parameter takes it (an integer for a float parameter as that
    float); ScenarioError for a value the node would refuse: of another type, outside the
    parameter's range or choices."""
    default = parameter.default
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ScenarioError(path, key, f'must be true or false, got {value!r}')
    elif isinstance(default, (int, float)):
        value = _number(path, key, value, parameter.low, parameter.high, isinstance(default, int),
                        f'the range of {node} parameter {parameter.name}')
        value = type(default)(value)
    elif not isinstance(value, str):
        raise ScenarioError(path, key, f'must be a string, got {value!r}')
    if parameter.choices:
        _choice(path, key, value, parameter.choices)
    return value


def _choice(path, key, value, choices):
    if value not in choices:
        raise ScenarioError(path, key, f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def block_keys(key):
    """The parameters the block key takes: every parameter of its node's table but those
    the scenario's top-level keys set."""
    _, table, set_above = BLOCKS[key]
    return tuple(p.name for p in table if p.name not in set_above)


def _block(path, key, value):
    """The block key's parameters, each checked and typed as its node takes it."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(path, key, f'must be a mapping of parameter names to values, got {value!r}')
    node, table, _ = BLOCKS[key]
    known = block_keys(key)
    for name in value:
        if name not in known:
            what = ("set by the scenario's top-level keys, not in the block" if name in table.parameters
                    else 'unknown parameter')
            raise ScenarioError(path, f'{key}.{name}', f"{what} (known: {', '.join(known)})")
    return {name: _parameter(path, f'{key}.{name}', v, node, table[name]) for name, v in value.items()}


def _relative(path, value):
    """A path from the scenario relative to the scenario file's directory."""
    value = Path(str(value)).expanduser()
    return value if value.is_absolute() else (path.parent / value).resolve()


def _lining(path, value):
    """The scenario's lining as the name the nodes take: new, worn, the canonical name of a
    lining state (0.3 -> 'state:0.3', 0 -> 'new') or the absolute path of a CSV table."""
    problem = f'must be new, worn, a lining state (0.3 or state:0.3) or a .csv table, got {value!r}'
    try:
        state = lining_state(value)
    except LiningStateError as error:
        raise ScenarioError(path, 'lining', str(error)) from None
    if state is not None:
        return lining_state_name(state)
    if not isinstance(value, str) or not (value in LININGS or value.endswith('.csv')):
        raise ScenarioError(path, 'lining', problem)
    return str(_relative(path, value)) if value.endswith('.csv') else value


def validate(s):
    """Check every field of a Scenario and normalise paths; raises ScenarioError."""
    p = s.path
    s.lining = _lining(p, s.lining)
    _choice(p, 'time_mode', s.time_mode, TIME_MODES)
    _choice(p, 'controller', s.controller, CONTROLLERS)
    _number(p, 'duration_s', s.duration_s, 1e-6, 1e6)
    _parameter(p, 'publish_rate_hz', s.publish_rate_hz, 'dynamics_node', DYNAMICS_TABLE['publish_rate_hz'])
    try:
        period = Period.from_rate(s.publish_rate_hz)
    except ValueError:
        raise ScenarioError(p, 'publish_rate_hz', f'{s.publish_rate_hz} Hz gives no whole number of '
                            'nanoseconds per period') from None
    _parameter(p, 'lookahead_periods', s.lookahead_periods, 'profile_player',
               PLAYER_TABLE['lookahead_periods'])
    _parameter(p, 'thermal_coupling_period_s', s.thermal_coupling_period_s, 'dynamics_node',
               DYNAMICS_TABLE['thermal_coupling_period_s'])
    try:
        period.whole_periods(s.thermal_coupling_period_s)
    except ValueError:
        raise ScenarioError(p, 'thermal_coupling_period_s', f'{s.thermal_coupling_period_s!r} s is '
                            f'not a whole number of periods ({s.period_s!r} s)') from None
    if s.time_mode == 'lockstep' and s.controller == 'profile_player' \
            and s.lookahead_periods < s.coupling_periods:
        raise ScenarioError(p, 'lookahead_periods', f'{s.lookahead_periods} is shorter than the thermal '
                            f'coupling period ({s.coupling_periods} periods): lockstep /clock comes '
                            'once per coupling period, so the player must publish at least that far ahead')
    _parameter(p, 'lining_temperature_C', s.lining_temperature_C, 'dynamics_node',
               DYNAMICS_TABLE['default_lining_temperature_C'])
    _parameter(p, 'peer_timeout_s', s.peer_timeout_s, 'dynamics_node', DYNAMICS_TABLE['peer_timeout_s'])
    _number(p, 'foxglove_port', s.foxglove_port, 0, 65535, integer=True)
    if not isinstance(s.namespace, str) or not NAMESPACE.fullmatch(s.namespace):
        raise ScenarioError(p, 'namespace', 'must be a ROS namespace such as /rig1 (letters, digits, '
                            f"'_', separated by '/'), or '' for the root; got {s.namespace!r}")
    s.namespace = '/' + s.namespace.strip('/') if s.namespace.strip('/') else ''
    for key in ('composed', 'foxglove'):
        if not isinstance(getattr(s, key), bool):
            raise ScenarioError(p, key, f'must be true or false, got {getattr(s, key)!r}')
    if not isinstance(s.thermal_coupling, bool):
        raise ScenarioError(p, 'thermal_coupling', f'must be true or false, got {s.thermal_coupling!r}')
    for key in ('controller_source_id', 'profile_source_id'):
        if not isinstance(getattr(s, key), str):
            raise ScenarioError(p, key, f'must be a string, got {getattr(s, key)!r}')
    if not isinstance(s.profile, str) or not s.profile:
        raise ScenarioError(p, 'profile', f'must be a shipped profile name or a file path, got {s.profile!r}')
    if Path(s.profile).suffix.lower() in ('.csv', '.yaml', '.yml', '.mcap') or '/' in s.profile:
        s.profile = str(_relative(p, s.profile))          # a file, or a recorded bag
        if not Path(s.profile).exists():
            raise ScenarioError(p, 'profile', f'no such file or bag: {s.profile}')
    s.output_dir = Path(str(s.output_dir)).expanduser().absolute()
    s.dynamics = _block(p, 'dynamics', s.dynamics)
    s.thermal = _block(p, 'thermal', s.thermal)
    s.recorder = _block(p, 'recorder', s.recorder)
    for key in DYNAMICS_FILE_KEYS:
        if s.dynamics.get(key):
            s.dynamics[key] = str(_relative(p, s.dynamics[key]))
    if s.thermal.get('parameters_file'):
        s.thermal['parameters_file'] = str(_relative(p, s.thermal['parameters_file']))
    return s


def profile_path(scenario):
    """The profile file the scenario plays (a shipped name resolved)."""
    from clutch_driver_input.profiles import shipped
    if Path(scenario.profile).is_absolute():
        return Path(scenario.profile)
    try:
        return shipped(scenario.profile)
    except ValueError as error:
        raise ScenarioError(scenario.path, 'profile', str(error)) from None


# ---- the mapping: one scenario -> every node's parameters and coupled.simulate ----------
def dynamics_parameters(s):
    """ROS parameters of dynamics_node."""
    params = {'lining': s.lining, 'time_mode': s.time_mode,
              'publish_rate_hz': float(s.publish_rate_hz), 'duration_s': float(s.duration_s),
              'thermal_coupling': s.thermal_coupling,
              'thermal_coupling_period_s': float(s.thermal_coupling_period_s),
              'default_lining_temperature_C': float(s.lining_temperature_C),
              'accepted_source_id': s.controller_source_id,
              'peer_timeout_s': float(s.peer_timeout_s),
              # the dynamics block may name more (a recorder on another host: its bag from t = 0)
              'wait_for_subscribers': 'recorder,thermal_node' if s.thermal_coupling else 'recorder'}
    params.update(s.dynamics)
    return params


def thermal_parameters(s):
    """ROS parameters of thermal_node."""
    # the recorder subscribes clutch_temperatures when it sees the topic: the thermal node
    # takes contacts (and the dynamics node, waiting for it, starts) only after that (the
    # thermal block may name other nodes)
    params = {'lining': thermal_lining(s), 'period_s': s.period_s, 'wait_for_subscribers': 'recorder'}
    params.update(thermal_overrides(s))
    params.update(s.thermal)
    return params


def thermal_lining(s):
    """The thermal network's lining: 'new' / 'worn' / a lining state (the same name as the
    dynamics); with a CSV friction table 'new'."""
    return 'new' if s.lining.endswith('.csv') else s.lining


def thermal_overrides(s):
    """ThermalParameters overrides, the node's defaults filled in (the node passes all three)."""
    return {k: s.thermal.get(k, default) for k, default in THERMAL_DEFAULTS.items()}


def profile_player_parameters(s):
    """ROS parameters of profile_player."""
    return {'profile': s.profile, 'profile_source_id': s.profile_source_id,
            'time_mode': s.time_mode, 'period_s': s.period_s,
            'lookahead_periods': int(s.lookahead_periods),
            'source_id': s.controller_source_id or 'profile_player',
            # the recorder too: a command sent before its subscription matched is lost to
            # the bag (a separate recorder discovered the player's topic late: 330 missing)
            'wait_for_subscriber': 'dynamics_node,recorder',
            # the dynamics node ends the run at duration_s; until then the last value holds
            'on_end': 'hold'}


def recorder_parameters(s, bag_dir):
    """ROS parameters of the recorder writing to bag_dir."""
    return {'output': str(bag_dir), 'discovery_period_s': 0.05, **s.recorder}


def node_parameters(s, bag_dir):
    """{(package, executable, node name): ROS parameters} of the suite for scenario s."""
    nodes = {('clutch_bag', 'recorder', 'recorder'): recorder_parameters(s, bag_dir)}
    if s.foxglove:
        nodes[('clutch_bag', 'foxglove_bridge', 'foxglove_bridge')] = {'port': s.foxglove_port}
    nodes[('clutch_thermal', 'thermal_node', 'thermal_node')] = thermal_parameters(s)
    nodes[('clutch_dynamics', 'dynamics_node', 'dynamics_node')] = dynamics_parameters(s)
    if s.controller == 'profile_player':
        nodes[('clutch_driver_input', 'profile_player', 'profile_player')] = profile_player_parameters(s)
    return nodes


def simulate_arguments(s):
    """Keyword arguments of clutch_bringup.coupled.simulate for scenario s (no loads)."""
    overrides = {k: v for k, v in s.dynamics.items() if k in DRIVELINE_OVERRIDES}
    return dict(lining=s.lining, period_ns=s.period_ns, thermal_coupling=s.thermal_coupling,
                coupling_periods=s.coupling_periods,
                topology=s.dynamics.get('topology_file') or None,
                dynamics_parameters=s.dynamics.get('parameters_file') or None,
                dynamics_overrides=overrides,
                thermal_parameters=s.thermal.get('parameters_file') or None,
                thermal_overrides=thermal_overrides(s),
                lining_temperature_C=float(s.lining_temperature_C))


def _profile(s):
    from clutch_driver_input.profiles import ProfileError, load_profile
    try:
        return load_profile(profile_path(s), s.profile_source_id)
    except (ProfileError, OSError) as error:
        raise ScenarioError(s.path, 'profile', str(error)) from None


def clamp_loads(s):
    """The clamp loads [N] the profile player commands at each period start."""
    from clutch_bringup.profile_periods import profile_loads
    return profile_loads(_profile(s), s.periods, s.period_ns)


def driver_inputs(s):
    """{engine_torque_demands_Nm, brake_torques_Nm} the profile player commands with them
    (keyword arguments of coupled.simulate)."""
    from clutch_bringup.profile_periods import profile_driver_inputs
    return profile_driver_inputs(_profile(s), s.periods, s.period_ns)


def scenario_text(s):
    """The scenario as a scenario file, paths resolved (what a run records next to its bag)."""
    values = {key: getattr(s, key) for key in TOP_KEYS}
    values['output_dir'] = str(s.output_dir)
    return (f'# scenario {s.name} as run (from {s.path})\n'
            + yaml.safe_dump({'scenario': values}, default_flow_style=False, sort_keys=False))


def params_file_text(parameters_by_node, namespace=''):
    """A ROS 2 params file (--params-file) for {node name: parameters} in a namespace."""
    return yaml.safe_dump({f'{namespace}/{name}': {'ros__parameters': params}
                           for name, params in parameters_by_node.items()},
                          default_flow_style=False, sort_keys=False)


def ros_arguments(s):
    """The --ros-args of every node of the suite beyond its parameters: a rig in a namespace
    has its nodes there and its simulated time on <namespace>/clock (/clock is one per ROS
    graph, and two rigs in lockstep would share it)."""
    if not s.namespace:
        return []
    return ['-r', f'__ns:={s.namespace}', '-r', '/clock:=clock']


def run_label(s):
    """The run's name, the one rule of run_suite and the launch file: the scenario's name,
    then the value of every override that changes what it runs, in LABEL_KEYS order (a
    file by its name, a namespace without its slashes), so that `run_suite engagement_new
    --lining worn --time-mode realtime` and `lining:=worn time_mode:=realtime` both record
    engagement_new-worn-realtime-<stamp>."""
    parts = [s.name]
    for key in LABEL_KEYS:
        if key in s.overrides:
            value = str(getattr(s, key)).strip('/')
            parts.append(value.replace('/', '_') if key == 'namespace' else Path(value).name or value)
    return '-'.join(parts)
