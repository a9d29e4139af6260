# A two-inertia clutch rig: a driving flywheel and a driven disc, no shafts. With a
# constant clamp load, constant mu and no drive torque, the slip decays linearly and the
# lock-up time has the closed form
#   t_lock = slip_0 * I_fw * I_disc / ((I_fw + I_disc) * T_f),  T_f = Z r_eff mu F_n.
# The engine acting on the flywheel is the parameter file's: the shipped one
# (gkinis2019_parameters.yaml) drives it with a mean torque, harmonics, an idle governor
# and a motoring torque, so the rig as shipped is not the closed form. For it, switch the
# drive off with the overrides of NO_DRIVE_TORQUE in src/clutch_dynamics/test/test_dynamics_model.py:
#   DrivelineSimulator.from_config(topology=data_path('two_inertia_rig.yaml'),
#       lining=<a constant-mu CSV>, engine_mean_torque_Nm=0.0,
#       engine_harmonic_amplitudes_Nm=[], engine_harmonic_phases_rad=[],
#       idle_governor_max_torque_Nm=0.0, engine_motoring_torque_Nm=0.0)
# The shipped idle governor and motoring torque, left on, make the lock-up ~2 % later
# (test_the_rig_with_the_shipped_idle_governor_is_not_the_closed_form).
source: clutch-hil test layout (closed-form lock-up, see src/clutch_dynamics/test/test_dynamics_model.py)
inertias:
  flywheel: 0.3
  clutch_disc: 0.045
shafts: []
gears: []
clutch: {driving: flywheel, driven: clutch_disc}
engine_torque_on: flywheel
road_load_on: []
