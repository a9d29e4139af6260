# The paper's single engagement (Gkinis, Rahmani & Rahnejat 2019, Section 5): the Fig. 2
# clamp-load reconstruction played by the profile player, NEW lining (Table 1), thermal
# feedback into mu(T) with the documented one-period lag, deterministic lockstep.
# Expect take-up judder with this lining: the 12.9 Hz slip mode grows before lock-up (no
# stick-slip with this profile; the hurried_takeoff profile gives stick-slip, README).
scenario:
  description: paper engagement (Fig. 2 clamp load), new lining, lockstep
  lining: new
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
