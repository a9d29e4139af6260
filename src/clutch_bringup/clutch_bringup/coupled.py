"""The offline coupled simulation: clamp-load input -> dynamics <-> thermal, no ROS.

Exactly the coupling and time semantics of `lockstep` (docs/architecture.md), written
once: the offline run, the re-simulation of a log, the lockstep-equivalence tests, the
paper's thermal scenarios and the benchmarks all call it.

Period k covers [t_k, t_k+1), t_k = k * period_ns / 1e9 [s]:
  1. F_k = clamp load commanded for t_k (zero-order hold over the period), limited to the
     dynamics' max_clamp_load_N like the dynamics node's input guard does;
  2. T_k = lining (disc) temperature of the thermal state at t_k (the initial temperature
     for k = 0): the one-period coupling lag of the thermal feedback into mu(v, T);
  3. the dynamics advance to t_k+1 with F_k and T_k held;
  4. the thermal network advances to t_k+1 with the friction work and face speeds at t_k+1.
Row 0 of every result array is the initial state at t_0 = 0.
"""
from dataclasses import dataclass

import numpy as np

from clutch_dynamics import kernel
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_thermal.network import ThermalNetwork

#: Columns of CoupledResult.thermal.
THERMAL_FIELDS = ('disc_temperature', 'flywheel_temperature', 'pressure_plate_temperature',
                  'heat_generated', 'heat_stored', 'heat_convected', 'heat_conducted_out')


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


def simulate(clamp_loads_N, *, lining='new', period_ns=1_000_000, thermal_coupling=True,
             topology=None, dynamics_parameters=None, dynamics_overrides=None,
             thermal_parameters=None, thermal_overrides=None, lining_temperature_C=20.0,
             simulator=None, network=None):
    """Run len(clamp_loads_N) coupled periods (module doc) and return a CoupledResult.

    clamp_loads_N : shape (K,), the clamp load [N] commanded for the start of each period
                    (a profile: profile_loads(); a log: the latest recorded command stamped
                    at or before each period start).
    lining_temperature_C : the temperature used for mu while thermal_coupling is off, and
                    the initial temperature otherwise (from the thermal parameters).
    simulator, network : continue from existing models instead of building new ones
                    (consecutive engagements); their times must equal 0 or be continued.
    """
    sim = simulator or DrivelineSimulator.from_config(
        topology=topology, parameters=dynamics_parameters, lining=lining,
        **(dynamics_overrides or {}))
    net = network
    if thermal_coupling and net is None:
        net = ThermalNetwork.from_config(parameters=thermal_parameters, lining=lining,
                                         **(thermal_overrides or {}))
    commanded = np.asarray(clamp_loads_N, dtype=float)
    periods = commanded.size
    width = kernel.record_width(len(sim.names))
    stamps = np.arange(periods + 1, dtype=np.int64) * int(period_ns)
    t0_ns = int(round(sim.t * 1e9))
    stamps += t0_ns
    dynamics = np.empty((periods + 1, width))
    thermal = np.full((periods + 1, len(THERMAL_FIELDS)), np.nan)
    loads = np.zeros(periods + 1)
    dynamics[0] = sim.record()
    i_fw, i_disc = sim.names.index(sim.topology.clutch_driving), sim.names.index(sim.topology.clutch_driven)
    omega = kernel.R_SCALARS + len(sim.names)
    if net is not None:
        thermal[0] = thermal_row(net.sample())
    temperature = thermal[0, 0] if net is not None else float(lining_temperature_C)
    max_load = sim.params.max_clamp_load_N
    for k in range(periods):
        load = min(float(commanded[k]), max_load)
        loads[k + 1] = load
        t_end = stamps[k + 1] / 1e9
        sim.advance_record(t_end, load, temperature, dynamics[k + 1])
        if net is not None:
            row = dynamics[k + 1]
            th = net.advance(t_end, row[kernel.R_W_FRICTION], row[omega + i_fw], row[omega + i_disc])
            thermal[k + 1] = thermal_row(th)
            temperature = th.disc_temperature
    return CoupledResult(stamps, dynamics, thermal, loads, sim, net)


def profile_loads(profile, periods, period_ns=1_000_000):
    """Clamp loads [N] of a clutch_driver_input Profile at the period starts, played from
    t = 0 exactly as the profile player plays it (profile time = stamp_ns / 1e9)."""
    return profile.clamp_load_at(np.arange(periods, dtype=np.int64) * int(period_ns) / 1e9)
