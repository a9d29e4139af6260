# Default parameters of thermal_node (load with: --ros-args --params-file <this file>).
thermal_node:
  ros__parameters:
    use_sim_time: true          # the dynamics node publishes /clock
    lining: new                 # new | worn; must match the dynamics node's lining
    time_mode: lockstep         # lockstep | realtime
    parameters_file: ''         # '' = shipped clutch_thermal/data/gkinis2019_thermal.yaml
    ambient_temperature_C: 20.0             # air around the clutch housing [degC]
    engine_compartment_temperature_C: 20.0  # engine side of the flywheel, crankshaft [degC]
    initial_temperature_C: 20.0             # all three bodies at the start [degC]
    period_s: 0.001             # contact period [s]; larger stamp gaps count as missed
    input_timeout_s: 0.5        # realtime: hold the last heat rate this long [s], then zero heat
