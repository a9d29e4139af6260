# A short lockstep run for tests and smoke checks: the first 0.4 s of the paper's engagement.
scenario:
  description: first 0.4 s of the paper engagement, new lining, lockstep (tests)
  lining: new
  profile: gkinis2019_fig2
  time_mode: lockstep
  duration_s: 0.4
  publish_rate_hz: 1000.0
  output_dir: bags
