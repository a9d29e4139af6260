"""The offline coupled simulation: clamp-load input -> dynamics <-> thermal, no ROS.

Exactly the coupling and time semantics of `lockstep`, because it follows the same period
protocol as the dynamics node (clutch_dynamics.period_protocol.LockstepCoupling: the clamp
load held over the period, judged by the node's input guard, and the lining temperature
held over each thermal coupling block); the thermal network answers every period like the
thermal node does. By default the whole run is one compiled call (clutch_bringup.
coupled_loop: the dynamics, the thermal network's step, the coupling rule and the energy
books; the guard's decisions, which do not depend on the model's state, are made before
it); compiled=False takes the Python path, a round per period through the node's own
objects, with the same numbers to the last bit (test/test_coupled_loop.py). The offline
run, the re-simulation of a log, the lockstep-equivalence tests, the paper's thermal
scenarios, the sweeps and the benchmarks call it. Row 0 of every result array is the
initial state at t_0.
"""
import math
from dataclasses import dataclass

import numpy as np

from clutch_bringup import coupled_loop
from clutch_bringup.profile_periods import (profile_driver_inputs, profile_loads,  # noqa: F401
                                            profile_times_s)
from clutch_common.cdr import TEMPERATURE_FIELDS
from clutch_common.time_base import THERMAL_COUPLING_PERIOD_S, Period
from clutch_dynamics import kernel
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings
from clutch_dynamics.period_protocol import (CouplingSettings, Divergence, LockstepCoupling,
                                             advance_period, advance_periods, divergence_message)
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


def commands_in_force(guard, stamps_ns, clamp_loads_N, demands_Nm, brakes_Nm, mean_torque_Nm):
    """(clamp loads [N], engine torque demands [N m], brake torques [N m]) in force in each
    period, shape (K,) each: the guard's decisions on the commands offered one per period,
    stamped at its start (a demand NaN: not commanded, the engine's mean torque). They do
    not depend on the model's state, so they are made before the compiled loop. Commands
    the guard takes as they are (finite, >= 0; a demand finite or NaN) are only clamped to
    its maxima, which numpy does for all of them at once (tested against the guard);
    otherwise the guard itself judges them one by one (rejected: the one before holds)."""
    s = guard.settings
    if (np.all(np.isfinite(clamp_loads_N) & (clamp_loads_N >= 0.0)) and not np.any(np.isinf(demands_Nm))
            and np.all(np.isfinite(brakes_Nm) & (brakes_Nm >= 0.0))):
        return (np.minimum(clamp_loads_N, s.max_clamp_load_N),
                np.where(np.isnan(demands_Nm), mean_torque_Nm, demands_Nm),
                np.minimum(brakes_Nm, s.max_brake_torque_Nm))
    held = np.empty((3, len(stamps_ns)))
    for k, (stamp, load, demand, brake) in enumerate(zip(stamps_ns.tolist(), clamp_loads_N.tolist(),
                                                        demands_Nm.tolist(), brakes_Nm.tolist())):
        guard.offer(stamp, stamp, load, '', None if math.isnan(demand) else demand, brake)
        held[0, k] = guard.held_at(stamp)
        demand, held[2, k] = guard.driver_at()
        held[1, k] = mean_torque_Nm if demand is None else demand
    return held[0], held[1], held[2]


def simulate(clamp_loads_N, *, engine_torque_demands_Nm=None, brake_torques_Nm=None,
             lining='new', period_ns=1_000_000, thermal_coupling=True,
             coupling_periods=None, topology=None, dynamics_parameters=None,
             dynamics_overrides=None, thermal_parameters=None, thermal_overrides=None,
             lining_temperature_C=20.0, simulator=None, network=None, compiled=True):
    """Run len(clamp_loads_N) coupled periods (module doc) and return a CoupledResult.

    clamp_loads_N : shape (K,), the clamp load [N] commanded for the start of each period
                    (a profile: profile_loads(); a log: the latest recorded command stamped
                    at or before each period start).
    engine_torque_demands_Nm, brake_torques_Nm : shape (K,) or None, the driver inputs
                    commanded with each clamp load (profile_driver_inputs()): an engine
                    torque demand [N m] (NaN: not commanded, the parameters' mean torque)
                    and a service brake torque [N m]; None: not commanded, no brake.
                    Every command meets the dynamics node's input guard (offline_guard): a
                    NaN, infinite or negative value (an infinite demand) is rejected and the
                    command before it stays in force, as in a lockstep node; a load or brake
                    torque above its maximum is clamped.
    coupling_periods : the thermal coupling period in periods (the node's
                    thermal_coupling_period_s / period): the lining temperature is held
                    over blocks of this many periods; None: the node's default,
                    time_base.THERMAL_COUPLING_PERIOD_S (10 periods at 1 kHz), so a plain
                    simulate() is a default lockstep run (1: the paper's every period).
    lining_temperature_C : the temperature used for mu while thermal_coupling is off, and
                    the initial temperature otherwise (from the thermal parameters).
    simulator, network : continue from existing models instead of building new ones
                    (consecutive engagements); their time must be a whole number of periods.
    compiled : True: the whole run in one compiled call (coupled_loop); False: the Python
                    path, a round per period through the node's own objects (the period
                    protocol, the simulator, ThermalNetwork.advance): the same numbers to
                    the last bit (tests).
    Raises period_protocol.Divergence if the dynamics state becomes non-finite.
    """
    sim = simulator or DrivelineSimulator.from_config(
        topology=topology, parameters=dynamics_parameters, lining=lining,
        period_s=Period(int(period_ns)).s, **(dynamics_overrides or {}))
    net = network
    if thermal_coupling and net is None:
        net = ThermalNetwork.from_config(parameters=thermal_parameters, lining=lining,
                                         **(thermal_overrides or {}))
    commanded = np.asarray(clamp_loads_N, dtype=float)
    periods = commanded.size
    demands = (np.full(periods, np.nan) if engine_torque_demands_Nm is None
               else np.asarray(engine_torque_demands_Nm, dtype=float))
    brakes = np.zeros(periods) if brake_torques_Nm is None else np.asarray(brake_torques_Nm, dtype=float)
    if commanded.ndim != 1 or demands.shape != commanded.shape or brakes.shape != commanded.shape:
        raise ValueError('clamp loads, engine torque demands and brake torques: 1-D, one per period')
    period_ns = int(period_ns)
    if coupling_periods is None:
        coupling_periods = Period(period_ns).whole_periods(THERMAL_COUPLING_PERIOD_S)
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
    problem = settings.problem()
    if problem:
        raise ValueError(problem)
    guard = offline_guard(sim.params)
    run = _run_compiled if compiled else _run_python
    run(sim, net, settings, guard, stamps, commanded, demands, brakes, dynamics, thermal, loads)
    return CoupledResult(stamps, dynamics, thermal, loads, sim, net, coupling_periods)


def _run_compiled(sim, net, settings, guard, stamps, commanded, demands, brakes, dynamics,
                  thermal, loads):
    """simulate's periods in one call of coupled_loop.run_blocks."""
    periods = commanded.size
    held_loads, held_demands, held_brakes = commands_in_force(
        guard, stamps[:-1], commanded, demands, brakes, sim.params.engine_mean_torque_Nm)
    loads[1:] = held_loads
    if periods == 0:
        return
    t_ends = stamps[1:] / 1e9
    q, v, w, state, model, work, buf, wbuf = sim.kernel_arguments()
    no_network = np.empty(0)
    code, k = coupled_loop.loop_for(sim.integrator).run_blocks(
        q, v, w, state, sim.t, t_ends, sim.step_s, held_loads, held_demands, held_brakes, model,
        work, buf, wbuf, settings.coupling_periods, settings.default_temperature_C,
        no_network if net is None else net.state, no_network if net is None else net.coefficients,
        sim.names.index(sim.topology.clutch_driving), sim.names.index(sim.topology.clutch_driven),
        dynamics, thermal)
    # the time reached: every period, or the end of the block that failed
    done = periods if code == coupled_loop.DONE else min(
        periods, (k // settings.coupling_periods + 1) * settings.coupling_periods)
    sim.t = float(t_ends[done - 1])
    sim.clamp_load = float(held_loads[done - 1])
    sim.lining_temperature = float(dynamics[done, kernel.R_TEMPERATURE])
    if code == coupled_loop.DIVERGED:
        raise Divergence(divergence_message(int(stamps[k + 1]), float(held_loads[k]), sim.step_s))
    if code != coupled_loop.DONE:
        row, omega = dynamics[k + 1], kernel.R_SCALARS + len(sim.names)
        raise ValueError(net.step_problem(
            code - coupled_loop.THERMAL, stamps[k + 1] / 1e9, row[kernel.R_W_FRICTION],
            row[omega + sim.names.index(sim.topology.clutch_driving)],
            row[omega + sim.names.index(sim.topology.clutch_driven)]))


def _run_python(sim, net, settings, guard, stamps, commanded, demands, brakes, dynamics,
                thermal, loads):
    """simulate's periods a round each through the node's objects (the reference path)."""
    periods = commanded.size
    first_period = int(stamps[0]) // settings.period_ns
    coupling = LockstepCoupling(settings, guard,
                                initial_temperature_C=thermal[0, 0] if net is not None else None,
                                first_period=first_period, commands_at_hand=True)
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
