"""The offline coupled simulation: clamp-load input -> dynamics <-> thermal, no ROS.

Exactly the coupling and time semantics of `lockstep`, because it drives the same period
protocol as the dynamics node (clutch_dynamics.period_protocol.LockstepCoupling: the clamp
load held over the period, limited by the node's input guard, and the lining temperature
held over each thermal coupling block); the thermal network answers every period like the
thermal node does. The periods of one coupling block of several periods advance in one
compiled call (the same numbers as one call per period). The offline run, the
re-simulation of a log, the lockstep-equivalence tests, the paper's thermal scenarios and
the benchmarks call it. Row 0 of every result array is the initial state at t_0.
"""
import math
from dataclasses import dataclass

import numpy as np

from clutch_common.cdr import TEMPERATURE_FIELDS
from clutch_dynamics import kernel
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings
from clutch_dynamics.period_protocol import (CouplingSettings, LockstepCoupling,
                                             advance_period, advance_periods)
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_thermal.network import ThermalNetwork

#: Columns of CoupledResult.thermal: the float64 fields of ClutchTemperatures, in order.
THERMAL_FIELDS = TEMPERATURE_FIELDS


@dataclass
class CoupledResult:
    """Per-period results: row k is the state at stamp_ns[k] (row 0: the initial state).

    dynamics: kernel record rows (read with simulator.sample_from_record), shape (K+1, w);
    thermal: shape (K+1, 7), columns THERMAL_FIELDS (NaN without thermal coupling);
    clamp_load_N: the load applied over the period ending at row k (row 0: 0).
    """

    stamp_ns: np.ndarray
    dynamics: np.ndarray
    thermal: np.ndarray
    clamp_load_N: np.ndarray
    simulator: DrivelineSimulator
    network: ThermalNetwork
    coupling_periods: int = 1       # the thermal coupling period [periods] of the run

    @property
    def t(self):
        return self.stamp_ns / 1e9

    def samples(self):
        """DynamicsSample per row (slow: for tests and reports, not for sweeps)."""
        return [self.simulator.sample_from_record(row) for row in self.dynamics]

    def column(self, name):
        """A thermal column by name, e.g. 'disc_temperature'."""
        return self.thermal[:, THERMAL_FIELDS.index(name)]


def thermal_row(sample):
    """The THERMAL_FIELDS of a ThermalSample, as a tuple."""
    return tuple(getattr(sample, name) for name in THERMAL_FIELDS)


def offline_guard(params):
    """The dynamics node's input guard as the offline run uses it: every command accepted
    from any source, loads and brake torques above their maximum clamped, no silence ramp."""
    return ClampLoadGuard(GuardSettings(max_clamp_load_N=params.max_clamp_load_N,
                                        max_brake_torque_Nm=params.max_brake_torque_Nm,
                                        accepted_source_id='', input_timeout_s=math.inf))


def simulate(clamp_loads_N, *, engine_torque_demands_Nm=None, brake_torques_Nm=None,
             lining='new', period_ns=1_000_000, thermal_coupling=True,
             coupling_periods=1, topology=None, dynamics_parameters=None,
             dynamics_overrides=None, thermal_parameters=None, thermal_overrides=None,
             lining_temperature_C=20.0, simulator=None, network=None):
    """Run len(clamp_loads_N) coupled periods (module doc) and return a CoupledResult.

    clamp_loads_N : shape (K,), finite and >= 0, the clamp load [N] commanded for the start
                    of each period (a profile: profile_loads(); a log: the latest recorded
                    command stamped at or before each period start).
    engine_torque_demands_Nm, brake_torques_Nm : shape (K,) or None, the driver inputs
                    commanded with each clamp load (profile_driver_inputs()): an engine
                    torque demand [N m] (NaN: not commanded, the parameters' mean torque)
                    and a service brake torque [N m]; None: not commanded, no brake.
    coupling_periods : the thermal coupling period in periods (the node's
                    thermal_coupling_period_s / period): the lining temperature is held
                    over blocks of this many periods.
    lining_temperature_C : the temperature used for mu while thermal_coupling is off, and
                    the initial temperature otherwise (from the thermal parameters).
    simulator, network : continue from existing models instead of building new ones
                    (consecutive engagements); their time must be a whole number of periods.
    Raises period_protocol.Divergence if the dynamics state becomes non-finite.
    """
    sim = simulator or DrivelineSimulator.from_config(
        topology=topology, parameters=dynamics_parameters, lining=lining,
        **(dynamics_overrides or {}))
    net = network
    if thermal_coupling and net is None:
        net = ThermalNetwork.from_config(parameters=thermal_parameters, lining=lining,
                                         **(thermal_overrides or {}))
    commanded = np.asarray(clamp_loads_N, dtype=float)
    if not np.all(np.isfinite(commanded) & (commanded >= 0.0)):
        raise ValueError('clamp loads must be finite and >= 0 N')
    periods = commanded.size
    demands = (np.full(periods, np.nan) if engine_torque_demands_Nm is None
               else np.asarray(engine_torque_demands_Nm, dtype=float))
    brakes = np.zeros(periods) if brake_torques_Nm is None else np.asarray(brake_torques_Nm, dtype=float)
    if demands.shape != commanded.shape or brakes.shape != commanded.shape:
        raise ValueError('engine torque demands and brake torques: one per clamp load')
    if not (np.all(np.isfinite(demands) | np.isnan(demands)) and np.all(np.isfinite(brakes) & (brakes >= 0))):
        raise ValueError('engine torque demands must be finite or NaN, brake torques finite and >= 0 N m')
    period_ns = int(period_ns)
    first_period = round(sim.t * 1e9 / period_ns)
    stamps = (np.arange(periods + 1, dtype=np.int64) + first_period) * period_ns
    dynamics = np.empty((periods + 1, kernel.record_width(len(sim.names))))
    thermal = np.full((periods + 1, len(THERMAL_FIELDS)), np.nan)
    loads = np.zeros(periods + 1)
    dynamics[0] = sim.record()
    if net is not None:
        thermal[0] = thermal_row(net.sample())
    settings = CouplingSettings(period_ns=period_ns, coupling_periods=coupling_periods,
                                thermal_coupling=net is not None,
                                default_temperature_C=float(lining_temperature_C))
    coupling = LockstepCoupling(settings, offline_guard(sim.params),
                                initial_temperature_C=thermal[0, 0] if net is not None else None,
                                first_period=first_period)
    coupling.start(0)
    i_fw, i_disc = sim.names.index(sim.topology.clutch_driving), sim.names.index(sim.topology.clutch_driven)
    omega = kernel.R_SCALARS + len(sim.names)
    k = 0
    while k < periods:
        # one thermal coupling block: its periods' inputs need no temperature but the one
        # of its start, so the dynamics run them in one compiled call
        block, first = [], k
        while k < periods and (k == first or not coupling.at_block_start()):
            demand = float(demands[k])
            coupling.offer_clamp_load(int(stamps[k]), float(commanded[k]), '',
                                      None if math.isnan(demand) else demand, float(brakes[k]))
            block.append(coupling.next_period(0))
            k += 1
        rows = dynamics[first + 1:k + 1]
        loads[first + 1:k + 1] = [inputs.clamp_load_N for inputs in block]
        if len(block) == 1:         # a call per period costs less than a batch of one
            advance_period(sim, block[0], rows[0])
        else:
            advance_periods(sim, block, rows)
        if net is not None:
            for inputs, row, out in zip(block, rows, thermal[first + 1:k + 1]):
                th = net.advance(inputs.t_end_ns / 1e9, row[kernel.R_W_FRICTION], row[omega + i_fw],
                                 row[omega + i_disc])
                out[:] = thermal_row(th)
                coupling.offer_temperature(inputs.t_end_ns, th.disc_temperature)
    return CoupledResult(stamps, dynamics, thermal, loads, sim, net, coupling_periods)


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
