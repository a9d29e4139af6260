# The paper's engagement in real time (HIL): the dynamics node steps on the wall clock at
# 1 kHz with stamps on the system clock, t = 0 at the controller's first command; the
# profile player publishes one command per period (or replace it by your own controller:
# controller: external, and set controller_source_id to its ClampLoad.source_id).
scenario:
  description: paper engagement (Fig. 2 clamp load), new lining, realtime at 1 kHz
  lining: new
  profile: gkinis2019_fig2
  time_mode: realtime
  duration_s: 1.0
  publish_rate_hz: 1000.0
  output_dir: bags
  controller: profile_player
  controller_source_id: profile_player
  thermal_coupling: true
