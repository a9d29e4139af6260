# gkinis2019_fig8_consecutive: the series of consecutive 0.5 s engagements of Gkinis,
# Rahmani & Rahnejat (2019), Fig. 8 (lining just below 60 °C with the new lining).
#
# ASSUMPTION. The paper says only "a series of consecutive engagements at a constant
# realistic engagement time of 0.5 s"; it prints neither the number of engagements nor
# what happens between them. Our cycle (period 4.0 s, 20 cycles, 80 s), a driver who
# takes off, drives on, declutches, brakes to a stop and waits:
# - engage: the Fig. 2 reconstruction (gkinis2019_fig2.csv), 0 -> 0.5 s, 400 N -> 10 kN,
#   with the take-off throttle (engine torque not commanded: the dynamics' 250 N m);
# - hold: that file already holds 10 kN from 0.5 s to 1.0 s (no extra hold);
# - release: linear ramp 10 kN -> 0 N over 0.1 s (pedal pressed), and from its start the
#   throttle closed (-40 N m: the engine's motoring torque) and the service brake on
#   (3 kN m at the wheels: 0.87 g on the wheel inertias of Table A3, which carry the
#   vehicle): the vehicle stops;
# - dwell: clutch open, brake on, throttle closed for 2.9 s: the idle governor brings the
#   engine back to its 100 rad/s idle (from about 150 rad/s at the closed throttle's
#   -40 N m on 1.3 kg m^2: about 1.6 s), so every engagement is a take-off from rest at
#   idle, as the paper's Section 5 describes it. (With a 0.9 s dwell the engine would
#   start every next take-off faster, up to 250 rad/s, and the clutch would get hotter.)
# 20 engagements: at the paper's ~2.4 K per engagement (20 -> 22.4 °C, Fig. 7a) the
# lining needs about 17 engagements to approach 60 °C before cooling losses.
description: Fig. 8 consecutive engagements, 20 x (0.5 s engage, 0.5 s hold, 0.1 s release, 2.9 s braked at idle)
source: Gkinis, Rahmani & Rahnejat (2019), Appl. Sci. 9(20):4287, Fig. 8 and Table A1; cycle assumed
samples_file: gkinis2019_fig2.csv
interpolation: linear
repeat:
  count: 20
  hold [s]: 0.0
  release [s]: 0.1
  dwell [s]: 2.9
  between:                      # release and dwell: closed throttle, brake on
    engine_torque_demand [N m]: -40.0
    brake_torque [N m]: 3000.0
