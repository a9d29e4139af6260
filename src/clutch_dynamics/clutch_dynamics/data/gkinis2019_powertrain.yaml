# Driveline topology of the rear-wheel-drive light truck of Gkinis, Rahmani & Rahnejat
# (2019), Appl. Sci. 9:4287, Fig. 1, with the values of Table A3.
#
# inertias: every physical inertia of Fig. 1 (I1..I11).
# shafts:   torsional spring k and damper c between two inertias (Table A3 k1..k7, c1..c7).
# gears:    rigid gear pairs, angle(input) = ratio * angle(output) (Eqs. 10-11). The output
#           inertia names the generalised coordinate of the pair, so the paper's 9
#           coordinates theta1, 2, 3, 5, 7, 8, 9, 10, 11 are the inertias that are not a gear
#           input.
# clutch:   the dry friction contact, driving -> driven.
# engine_torque_on / road_load_on: where T_e (Eq. 29) and T_0/2 per wheel (Eqs. 7, 9) act.
source: Gkinis, Rahmani & Rahnejat (2019), Fig. 1 and Table A3
inertias:                       # [kg m^2] (Table A3 prints the unit as kg/m^2: a typo)
  engine: 1.0                   # I1
  flywheel: 0.3                 # I2
  clutch_disc: 0.045            # I3
  gearbox_input: 0.0015         # I4
  gearbox: 0.0028               # I5
  differential_input: 0.0022    # I6
  differential: 0.035           # I7
  left_half_shaft: 0.5          # I8
  left_wheel: 60.0              # I9 (road wheel and half vehicle)
  right_half_shaft: 0.5         # I10
  right_wheel: 60.0             # I11 (road wheel and half vehicle)
shafts:
  - {name: crankshaft,       between: [engine, flywheel],              "stiffness [N m/rad]": 20000.0,  "damping [N m s/rad]": 50.0}    # k1, c1
  - {name: clutch_damper,    between: [clutch_disc, gearbox_input],    "stiffness [N m/rad]": 15000.0,  "damping [N m s/rad]": 26.0}    # k2, c2
  - {name: propeller_shaft,  between: [gearbox, differential_input],   "stiffness [N m/rad]": 20000.0,  "damping [N m s/rad]": 50.0}    # k3, c3
  - {name: left_axle,        between: [differential, left_half_shaft], "stiffness [N m/rad]": 180000.0, "damping [N m s/rad]": 450.0}   # k4, c4
  - {name: left_tyre,        between: [left_half_shaft, left_wheel],   "stiffness [N m/rad]": 50000.0,  "damping [N m s/rad]": 125.0}   # k5, c5
  - {name: right_axle,       between: [differential, right_half_shaft], "stiffness [N m/rad]": 250000.0, "damping [N m s/rad]": 625.0}  # k6, c6
  - {name: right_tyre,       between: [right_half_shaft, right_wheel], "stiffness [N m/rad]": 50000.0,  "damping [N m s/rad]": 125.0}   # k7, c7
gears:
  - {name: first_gear,  input: gearbox_input,      output: gearbox,      "ratio [-]": 3.5}    # n1, Eq. 10
  - {name: final_drive, input: differential_input, output: differential, "ratio [-]": 4.25}   # n2, Eq. 11
clutch: {driving: flywheel, driven: clutch_disc}
engine_torque_on: engine
road_load_on: [left_wheel, right_wheel]
