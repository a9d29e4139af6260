# engagement_map: when does the paper's take-off judder, and how hot does the lining get,
# as the engagement gets faster or slower and the lining wears from new (0) to worn (1)?
# Base: the paper's engagement (engagement_new: the Fig. 2 reconstruction, which reaches
# its 10 kN at 0.5 s). engagement_time_s replays that profile faster or slower; the
# engine torque axis is aggregated on the map (max: a cell is inside the operating region
# only when it is for both torques). 7 x 5 x 2 = 70 points of 0.8 s simulated time.
#   sweep run engagement_map
sweep:
  description: engagement time x lining state (x engine torque), paper's take-off
  scenario: engagement_new
  fixed:
    duration_s: 0.8                # simulated time [s] of every point
  axes:
    engagement_time_s: [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
    lining_state: {from: 0.0, to: 1.0, count: 5}
    engine_mean_torque_Nm: [200.0, 300.0]
  sampling: grid
  outputs: [final_lockup_s, stick_slip_transitions, judder_index_rad_s2,
            peak_disc_temperature_C, final_disc_temperature_C, peak_pressure_plate_temperature_C,
            friction_work_J, energy_balance_residual_J]
  map:
    x: engagement_time_s
    y: lining_state
    aggregate: max                 # worst case over engine_mean_torque_Nm
    limits:
      judder_index_rad_s2: 300.0   # take-up judder [rad/s^2] (new lining, paper engagement: ~410)
      peak_disc_temperature_C: 21.0
