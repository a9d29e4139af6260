# The paper's single engagement (Gkinis, Rahmani & Rahnejat 2019, Section 5): the Fig. 2
# clamp-load reconstruction played by the profile player, WORN lining (Table 1), thermal
# feedback into mu(T) with the documented one-period lag, deterministic lockstep.
# Expect a smooth engagement with this lining.
scenario:
  description: paper engagement (Fig. 2 clamp load), worn lining, lockstep
  lining: worn
  profile: gkinis2019_fig2
  time_mode: lockstep
  duration_s: 1.0              # simulated time [s] (the profile's length)
  publish_rate_hz: 1000.0      # period 1 ms on every node
  lookahead_periods: 50
  output_dir: bags             # relative to the working directory (like ros2 bag record)
  controller: profile_player
  controller_source_id: profile_player
  thermal_coupling: true
  dynamics: {}                 # physics from gkinis2019_parameters.yaml
  thermal: {}                  # 20 degC ambient, engine compartment and initial temperature
  recorder: {compression: none}
