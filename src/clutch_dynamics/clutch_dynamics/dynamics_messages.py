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

    def messages(self, row, stamp_ns):
        """(DrivelineState bytes, ClutchContact bytes) of one record row, from one list of
        its numbers (a numpy access per field costs more than the packing)."""
        values = row.tolist()
        n, q0 = self.n, r.R_SCALARS
        v0 = q0 + n
        state = self._state.write(
            stamp_ns, values[q0:v0], values[v0:v0 + n], values[v0 + n:v0 + 2 * n],
            (values[r.R_ENGINE_TORQUE], values[r.R_ROAD_TORQUE], values[r.R_VEHICLE_SPEED]))
        flywheel, disc = values[v0 + self._driving], values[v0 + self._driven]
        slip = flywheel - disc
        contact = self._contact.write(stamp_ns, int(values[r.R_MODE]), (
            values[r.R_FRICTION_TORQUE], flywheel, disc, slip, abs(slip) * self._sliding_radius_m,
            values[r.R_MU], values[r.R_CLAMP], values[r.R_TEMPERATURE],
            values[r.R_FRICTION_POWER], values[r.R_W_FRICTION]))
        return state, contact
