# gkinis2019_fig8_consecutive: the series of consecutive 0.5 s engagements of Gkinis,
# Rahmani & Rahnejat (2019), Fig. 8 (lining just below 60 °C with the new lining).
#
# ASSUMPTION. The paper says only "a series of consecutive engagements at a constant
# realistic engagement time of 0.5 s"; it prints neither the number of engagements nor
# what happens between them. Our cycle (period 2.0 s, 20 cycles, 40 s):
# - engage: the Fig. 2 reconstruction (gkinis2019_fig2.csv), 0 -> 0.5 s, 400 N -> 10 kN;
# - hold: that file already holds 10 kN from 0.5 s to 1.0 s (no extra hold);
# - release: linear ramp 10 kN -> 0 N over 0.1 s (pedal pressed);
# - dwell: clutch open (0 N) for 0.9 s, the time the powertrain is given to re-synchronise
#   (engine back to its 100 rad/s idle, slip re-established) before the next engagement
#   starts again at 400 N. Whether the driveline actually re-synchronises in that time is
#   up to the dynamics model / scenario (e.g. resetting the speeds at each engagement).
# 20 engagements: at the paper's ~2.4 K per engagement (20 -> 22.4 °C, Fig. 7a) the
# lining needs about 17 engagements to approach 60 °C before cooling losses.
description: Fig. 8 consecutive engagements, 20 x (0.5 s engage, 0.5 s hold, 0.1 s release, 0.9 s dwell)
source: Gkinis, Rahmani & Rahnejat (2019), Appl. Sci. 9(20):4287, Fig. 8 and Table A1; cycle assumed
samples_file: gkinis2019_fig2.csv
interpolation: linear
repeat:
  count: 20
  hold [s]: 0.0
  release [s]: 0.1
  dwell [s]: 0.9
