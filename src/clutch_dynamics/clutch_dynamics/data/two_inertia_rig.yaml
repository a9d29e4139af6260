# A two-inertia clutch rig: a driving flywheel and a driven disc, no shafts. With a
# constant clamp load, constant mu and no drive torque, the slip decays linearly and the
# lock-up time has the closed form
#   t_lock = slip_0 * I_fw * I_disc / ((I_fw + I_disc) * T_f),  T_f = Z r_eff mu F_n.
source: clutch-hil test layout (closed-form lock-up, see tests/test_dynamics_model.py)
inertias:
  flywheel: 0.3
  clutch_disc: 0.045
shafts: []
gears: []
clutch: {driving: flywheel, driven: clutch_disc}
engine_torque_on: flywheel
road_load_on: []
