# The 4-DOF clutch judder layout of the paper's ref. [12] (Gkinis, Rahmani & Rahnejat 2017,
# Proc. IMechE K 231:493): engine+flywheel, clutch disc, transmission, vehicle. Ref. [12]
# is not available here, so the values are those of Table A3 lumped onto four coordinates
# (assumption): engine+flywheel = I1 + I2 (rigid crankshaft), disc = I3, transmission =
# gearbox (I4 on n1, I5), vehicle = differential output, half shafts and wheels
# (I7 + I8 + I9 + I10 + I11) behind the final drive (I6 on n2); the propeller shaft k3, c3
# is the one compliance behind the clutch damper (axles and tyres taken as rigid).
source: layout of ref. [12] with Table A3 values lumped (assumption, see header)
inertias:
  flywheel: 1.3
  clutch_disc: 0.045
  gearbox_input: 0.0015
  gearbox: 0.0028
  differential_input: 0.0022
  vehicle: 121.035
shafts:
  - {name: clutch_damper,   between: [clutch_disc, gearbox_input],  "stiffness [N m/rad]": 15000.0, "damping [N m s/rad]": 26.0}
  - {name: propeller_shaft, between: [gearbox, differential_input], "stiffness [N m/rad]": 20000.0, "damping [N m s/rad]": 50.0}
gears:
  - {name: first_gear,  input: gearbox_input,      output: gearbox, "ratio [-]": 3.5}
  - {name: final_drive, input: differential_input, output: vehicle, "ratio [-]": 4.25}
clutch: {driving: flywheel, driven: clutch_disc}
engine_torque_on: flywheel
road_load_on: [vehicle]
