"""The parameter table of thermal_node (clutch_thermal.thermal_node), without rclpy: the
node declares it, and the scenario loader (clutch_bringup.scenario) checks a scenario's
thermal block against it and gives the offline simulation the node's NETWORK_OVERRIDES.
"""
from clutch_common.parameters import Parameter, ParameterTable
from clutch_thermal.parameters import DEFAULT_PARAMETERS

PARAMETERS = ParameterTable(
    Parameter('lining', 'new', "lining of the network, a key of the parameter file's linings "
              "('new' / 'worn') or a lining state between them ('state:0.3'); must equal "
              'ClutchContact.lining of the dynamics'),
    Parameter('parameters_file', '', f'thermal parameter YAML; empty = shipped {DEFAULT_PARAMETERS.name}'),
    Parameter('ambient_temperature_C', 20.0, 'air temperature around the clutch housing [degC]',
              -60.0, 200.0),
    Parameter('engine_compartment_temperature_C', 20.0, 'engine-side air and crankshaft '
              'temperature [degC]', -60.0, 200.0),
    Parameter('initial_temperature_C', 20.0, 'initial temperature of disc, flywheel and pressure '
              'plate [degC]', -60.0, 400.0),
    Parameter('period_s', 0.001, 'contact period [s]: larger stamp gaps count as missed contacts',
              1e-5, 1.0),
    Parameter('wait_for_subscribers', '', 'comma-separated node names (e.g. recorder) that must '
              "subscribe to clutch_temperatures before this node subscribes clutch_contact; '' = "
              'none (subscribe at once)'),
    Parameter('start_wait_s', 10.0, 'wait at most this long [s, wall] for wait_for_subscribers; '
              'then subscribe clutch_contact anyway (WARN)', 0.0, 600.0),
    Parameter('input_timeout_s', 0.5, 'a clutch_contact silence longer than this [s, wall] is a '
              'WARN on /diagnostics', 1e-3, 3600.0, read_only=False),
)
#: the ThermalParameters overrides the node passes to ThermalNetwork.from_config (the
#: offline simulation passes the same, their defaults the node's)
NETWORK_OVERRIDES = ('ambient_temperature_C', 'engine_compartment_temperature_C',
                     'initial_temperature_C')
