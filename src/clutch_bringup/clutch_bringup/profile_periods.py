"""A profile played on the period grid, as the profile player plays it and coupled.simulate
takes it (coupled re-exports these): light to import, so that checking a sweep file needs
no compiled model.
"""
import numpy as np


def profile_times_s(periods, period_ns=1_000_000):
    """Profile times [s] of the period starts, as the profile player plays them from t = 0
    (profile time = stamp_ns / 1e9)."""
    return np.arange(periods, dtype=np.int64) * int(period_ns) / 1e9


def profile_loads(profile, periods, period_ns=1_000_000):
    """Clamp loads [N] of a clutch_driver_input Profile at the period starts."""
    return profile.clamp_load_at(profile_times_s(periods, period_ns))


def profile_driver_inputs(profile, periods, period_ns=1_000_000):
    """{engine_torque_demands_Nm, brake_torques_Nm} of a Profile at the period starts
    (keyword arguments of simulate)."""
    demands, brakes = profile.driver_inputs_at(profile_times_s(periods, period_ns))
    return {'engine_torque_demands_Nm': demands, 'brake_torques_Nm': brakes}
