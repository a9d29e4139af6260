"""Engagement metrics of an offline coupled run, with the log tools' own definitions.

A CoupledResult is turned into the engagement_metrics.Series that reading the bag of the
same run gives (row k = the messages stamped t_k; time = the header stamp in seconds,
sec + 1e-9 nanosec, as the bag reader computes it), and engagement_metrics.report
computes lock-up, stick-slip transitions, judder index, temperatures and the energy
residual from it: the numbers of ``inspect report`` on that bag, exactly.
"""
import numpy as np

from clutch_common.cdr import TEMPERATURE_FIELDS as THERMAL_FIELDS    # coupled.THERMAL_FIELDS
from clutch_common.stamps import NS_PER_S
from clutch_dynamics import engagement_metrics as engagement


#: the scalar entries of engagement.report [SI units in the names], the outputs a sweep offers
OUTPUTS = ('final_lockup_s', 'stick_slip_transitions', 'judder_index_rad_s2', 'friction_work_J',
           'final_vehicle_speed_m_s',
           'peak_disc_temperature_C', 'final_disc_temperature_C',
           'peak_flywheel_temperature_C', 'final_flywheel_temperature_C',
           'peak_pressure_plate_temperature_C', 'final_pressure_plate_temperature_C',
           'heat_generated_J', 'heat_stored_J', 'heat_convected_J', 'heat_conducted_out_J',
           'energy_balance_residual_J')
#: ClutchTemperatures fields -> the Series' clutch_temperatures columns
_TEMPERATURE_COLUMNS = {'disc_temperature': 'disc', 'flywheel_temperature': 'flywheel',
                        'pressure_plate_temperature': 'pressure_plate'}


def stamp_seconds(stamp_ns):
    """Header stamps [ns] as the bag reader turns them into seconds: sec + 1e-9 * nanosec."""
    sec, nanosec = np.divmod(np.asarray(stamp_ns, dtype=np.int64), NS_PER_S)
    return sec + 1e-9 * nanosec


def series(result):
    """The engagement.Series that the bag of this CoupledResult would give."""
    from clutch_dynamics import kernel     # numba: only to run, not to name the outputs
    out = engagement.Series()
    sim, rows = result.simulator, result.dynamics
    names = list(sim.names)
    n, t = len(names), stamp_seconds(result.stamp_ns)
    angle, speed, accel = (kernel.R_SCALARS + k * n for k in range(3))
    driving, driven = names.index(sim.topology.clutch_driving), names.index(sim.topology.clutch_driven)
    contact = out['clutch_contact']
    contact.update(t=t, state=rows[:, kernel.R_MODE], friction_work=rows[:, kernel.R_W_FRICTION],
                   friction_torque=rows[:, kernel.R_FRICTION_TORQUE],
                   slip_speed=rows[:, speed + driving] - rows[:, speed + driven])
    if engagement.DISC in names:       # the bag reader keeps only states with a clutch_disc
        disc = names.index(engagement.DISC)
        flywheel = (rows[:, speed + names.index(engagement.FLYWHEEL)] if engagement.FLYWHEEL in names
                    else np.full(len(t), np.nan))
        out['driveline_state'].update(
            t=t, disc_angle=rows[:, angle + disc], disc_speed=rows[:, speed + disc],
            disc_acceleration=rows[:, accel + disc], flywheel_speed=flywheel,
            vehicle_speed=rows[:, kernel.R_VEHICLE_SPEED])
    if result.network is not None:
        temperatures = out['clutch_temperatures']
        temperatures['t'] = t
        for index, name in enumerate(THERMAL_FIELDS):
            temperatures[_TEMPERATURE_COLUMNS.get(name, name)] = result.thermal[:, index]
    return out.finish()


def report(result):
    """engagement.report of the run: {name: value} with every OUTPUTS entry (None where the
    run gives none, e.g. no lock-up or no thermal coupling)."""
    return engagement.report(series(result))
