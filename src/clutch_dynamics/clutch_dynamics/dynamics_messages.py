"""The one mapping from the driveline's record rows to DrivelineState and ClutchContact
bytes (no rclpy): used by the dynamics node, the re-simulation's bags and the tests.

A record row (kernel.record_row layout) holds the state at the end of a period; the
messages carry it field for field: DrivelineState the per-coordinate angle, speed and
acceleration plus engine torque, road-load torque and vehicle speed; ClutchContact the
friction mode, torque, the two face speeds and their slip, the sliding speed at the
Table 1 radius, mu, the clamp load and lining temperature in use, the frictional power
and the cumulative friction work (the one quantity that couples dynamics and thermal).
The numbers are those of DrivelineSimulator.sample_from_record, bit for bit (tested).
"""
from clutch_common.cdr import ClutchContactWriter, DrivelineStateWriter

from clutch_dynamics import kernel as r


class SampleWriters:
    """CDR bytes of one simulator's record rows."""

    def __init__(self, simulator):
        n = len(simulator.names)
        self.n = n
        self._driving = simulator.names.index(simulator.topology.clutch_driving)
        self._driven = simulator.names.index(simulator.topology.clutch_driven)
        self._sliding_radius_m = simulator.params.sliding_speed_radius_m
        self._state = DrivelineStateWriter(simulator.names)
        self._contact = ClutchContactWriter(simulator.lining.name)

    def driveline_state(self, row, stamp_ns):
        n, q0 = self.n, r.R_SCALARS
        return self._state.write(
            stamp_ns, row[q0:q0 + n].tolist(), row[q0 + n:q0 + 2 * n].tolist(),
            row[q0 + 2 * n:q0 + 3 * n].tolist(),
            (float(row[r.R_ENGINE_TORQUE]), float(row[r.R_ROAD_TORQUE]),
             float(row[r.R_VEHICLE_SPEED])))

    def clutch_contact(self, row, stamp_ns):
        v0 = r.R_SCALARS + self.n
        flywheel = float(row[v0 + self._driving])
        disc = float(row[v0 + self._driven])
        slip = flywheel - disc
        return self._contact.write(stamp_ns, int(row[r.R_MODE]), (
            float(row[r.R_FRICTION_TORQUE]), flywheel, disc, slip,
            abs(slip) * self._sliding_radius_m, float(row[r.R_MU]), float(row[r.R_CLAMP]),
            float(row[r.R_TEMPERATURE]), float(row[r.R_FRICTION_POWER]),
            float(row[r.R_W_FRICTION])))
