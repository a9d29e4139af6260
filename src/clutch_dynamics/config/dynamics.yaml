# Example parameters of dynamics_node (load with: --ros-args --params-file <this file>).
# Physics values left out take the values of parameters_file.
dynamics_node:
  ros__parameters:
    lining: new                     # new | worn | path of a CSV table (Table 1 layout)
    topology_file: ''               # '' = the paper's powertrain (gkinis2019_powertrain.yaml)
    parameters_file: ''             # '' = the paper's parameters (gkinis2019_parameters.yaml)
    time_mode: realtime             # realtime (wall clock, HIL) | lockstep (deterministic)
    publish_rate_hz: 1000.0         # periods per second [Hz]
    duration_s: 0.0                 # simulated time to run [s]; 0 = until stopped
    thermal_coupling: true          # lockstep: wait for clutch_temperatures of each period
    publish_clock: true             # publish /clock (simulated time from 0)
    default_lining_temperature_C: 20.0   # mu(T) without clutch_temperatures [degC]
    temperature_timeout_s: 0.5      # realtime: fall back to the default after this silence [s];
                                    # lockstep: hold the last temperature this long [s, simulated]
    thermal_wait_timeout_s: 2.0     # lockstep: go on without a silent thermal node after [s, wall]
    max_catch_up_periods: 10        # realtime: extra periods per tick when behind [periods]
    peer_timeout_s: 30.0            # lockstep: wait this long for input publishers and for
                                    # subscribers to match [s, wall]
    start_wait_s: 1.0               # realtime: wait at most this long for subscribers [s, wall]
    start_settle_s: 0.5             # then this long more for the subscribers' side of the match [s, wall]
    # input guard (clamp_load is untrusted)
    accepted_source_id: profile_player   # '' = accept any source
    stale_timeout_s: 1.0            # reject stamps older than t - this [s]
    future_tolerance_s: 1.0         # reject stamps newer than t + this [s]
    input_timeout_s: 0.1            # realtime: silence after which the load ramps [s]
    safe_clamp_load_N: 0.0          # ramp target on silence [N] (0 = open the clutch)
    safe_ramp_rate_N_s: 20000.0     # ramp rate [N/s]
    # physics overrides (DrivelineParameters fields); left out here so that they take
    # the values of parameters_file. Uncomment to override:
    # integration_method: dop853    # dop853 | rk4
    # step_s: 1.0e-4                # inner step [s] (rk4: <= 96 us; dop853: <= 220 us)
    # engine_mean_torque_Nm: 250.0
    # max_clamp_load_N: 12000.0
