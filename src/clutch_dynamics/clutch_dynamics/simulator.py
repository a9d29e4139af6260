"""The driveline simulator: a stepper object over the compiled kernel (no rclpy).

    sim = DrivelineSimulator.from_config(lining='new')
    sample = sim.advance(0.001, clamp_load_N=400.0, lining_temperature_C=20.0)

`advance` integrates with the inputs held (zero-order hold) from `sim.t` to t_end with
fixed Runge-Kutta steps (methods.py) of `step_s` (the last one shortened to land on t_end) and stick-slip
events located inside the step. step_s is the parameters' step_s, or, when that is None
(the shipped parameters: 'model'), the model's own: the largest step that divides the
period and keeps the margins of stability.model_step on the linearised driveline. The shape a ROS timer wants: t, state, advance().
"""
import math
import warnings
from dataclasses import dataclass

import numpy as np

from clutch_common.compiled import contiguous_float64, entry_point

from . import kernel, stability
from .friction import FrictionMode, effective_radius, load_lining
from .parameters import DEFAULT_TOPOLOGY, data_path, load_parameters
from .topology import assemble, load_topology
from .kernel_codegen import generated_integrator
from .methods import tableau
from .modes import proportional_shaft_damping

#: the publish period the model's step divides unless told otherwise (1 kHz) [s]
DEFAULT_PERIOD_S = 1e-3


@dataclass(frozen=True)
class DynamicsSample:
    """Driveline and clutch state at time t; maps 1:1 onto DrivelineState and ClutchContact.

    names, angle [rad], omega [rad/s], alpha [rad/s^2]: per generalised coordinate.
    """

    t: float
    names: tuple
    angle: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    engine_torque: float          # T_e [N m]
    resistive_torque: float       # T_0 [N m]
    vehicle_speed: float          # [m/s]
    mode: FrictionMode
    friction_torque: float        # [N m], on the disc
    flywheel_speed: float         # driving half [rad/s]
    disc_speed: float             # driven half [rad/s]
    slip_speed: float             # [rad/s]
    sliding_speed: float          # [m/s]
    friction_coefficient: float   # [-]
    clamp_load: float             # [N]
    lining_temperature: float     # [degC]
    friction_power: float         # [W]
    friction_work: float          # [J]
    engine_work: float            # [J] cumulative
    damping_loss: float           # [J] cumulative
    road_load_work: float         # [J] cumulative
    kinetic_energy: float         # [J]
    potential_energy: float       # [J]
    lining: str


def compile_model(topology, params, lining):
    """Flat arrays of one driveline for the kernel (see kernel.rhs)."""
    names = topology.coordinates
    index = {name: i for i, name in enumerate(names)}
    coord = topology.coordinate_of
    full = assemble(topology)
    if params.damping_model == 'proportional':
        shaft_c = proportional_shaft_damping(topology, params.damping_ratio, params.damping_mode)
    else:
        shaft_c = [s.damping for s in topology.shafts]
    shaft_idx = np.zeros((len(topology.shafts), 2), dtype=np.int64)
    shaft_par = np.zeros((len(topology.shafts), 4))
    for j, s in enumerate(topology.shafts):
        (ca, ra), (cb, rb) = coord[s.a], coord[s.b]
        shaft_idx[j] = index[ca], index[cb]
        shaft_par[j] = ra, rb, s.stiffness, shaft_c[j]
    wheels = [coord[w] for w in topology.road_load_on]
    wheel_idx = np.array([index[c] for c, _ in wheels], dtype=np.int64)
    wheel_r = np.array([r for _, r in wheels], dtype=float)
    engine_coord, engine_ratio = coord[topology.engine_torque_on]
    p = params
    fp = np.zeros(kernel.N_FP)
    fp[kernel.F_TORQUE_PER_MU_N] = p.friction_faces * effective_radius(
        p.clutch_inner_radius_m, p.clutch_outer_radius_m)
    fp[kernel.F_SLIDING_RADIUS] = p.sliding_speed_radius_m
    fp[kernel.F_FIRING] = p.firing_frequency_per_revolution
    fp[kernel.F_WHEEL_RADIUS] = p.wheel_radius_m
    fp[kernel.F_ROLLING_FORCE] = (p.rolling_resistance_coefficient * p.vehicle_mass_kg
                                  * p.gravity_m_s2 * np.cos(p.grade_rad))          # Eq. 27
    fp[kernel.F_GRADE_FORCE] = p.vehicle_mass_kg * p.gravity_m_s2 * np.sin(p.grade_rad)
    fp[kernel.F_DRAG_FACTOR] = 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2  # Eq. 28
    fp[kernel.F_STANDSTILL] = p.standstill_speed_m_s
    fp[kernel.F_ENGINE_RATIO] = engine_ratio
    fp[kernel.F_IDLE_SPEED] = p.engine_idle_speed_rad_s
    fp[kernel.F_IDLE_GAIN] = p.idle_governor_gain_Nm_s_rad
    fp[kernel.F_IDLE_MAX_TORQUE] = p.idle_governor_max_torque_Nm
    fp[kernel.F_MOTORING_TORQUE] = p.engine_motoring_torque_Nm
    fp[kernel.F_FULL_LOAD_TORQUE] = p.engine_full_load_torque_Nm
    fp[kernel.F_RATED_SPEED] = p.engine_rated_speed_rad_s
    fp[kernel.F_CUTOFF_SPEED] = p.engine_cutoff_speed_rad_s
    fp[kernel.F_BRAKE_STANDSTILL] = p.brake_standstill_speed_m_s
    ip = np.zeros(4, dtype=np.int64)
    ip[kernel.I_N] = len(names)
    ip[kernel.I_ENGINE] = index[engine_coord]
    ip[kernel.I_DRIVING] = index[topology.clutch_driving]
    ip[kernel.I_DRIVEN] = index[topology.clutch_driven]
    harm = np.column_stack([p.engine_harmonic_amplitudes_Nm,
                            p.engine_harmonic_phases_rad]).reshape(-1, 2).astype(float)
    inputs = np.array([p.engine_mean_torque_Nm, 0.0])     # kernel.U_*: the driver's, per period
    model = kernel.Model(ip, fp, np.ascontiguousarray(np.diag(full.mass)), shaft_idx, shaft_par,
                         wheel_idx, wheel_r, harm, lining.temperatures, lining.speeds, lining.mu,
                         inputs)
    return model, full


def initial_speeds(topology, engine_speed):
    """Coordinates on the driving side of the clutch turn with the engine, the rest rest.

    Speeds follow the gear ratios, so every shaft starts unstressed and unstrained.
    """
    coord = topology.coordinate_of
    names = topology.coordinates
    omega = dict.fromkeys(names, 0.0)
    engine_c, engine_r = coord[topology.engine_torque_on]
    omega[engine_c] = engine_speed / engine_r
    reached, todo = {engine_c}, [engine_c]
    while todo:
        c = todo.pop()
        for s in topology.shafts:
            (ca, ra), (cb, rb) = coord[s.a], coord[s.b]
            for here, r_here, there, r_there in ((ca, ra, cb, rb), (cb, rb, ca, ra)):
                if here == c and there not in reached:
                    omega[there] = omega[c] * r_here / r_there
                    reached.add(there)
                    todo.append(there)
    if topology.clutch_driven in reached:
        raise ValueError('the clutch does not separate the engine side from the driven side '
                         '(a shaft bypasses it)')
    return np.array([omega[c] for c in names])


class DrivelineSimulator:
    """Stick-slip driveline of a topology, advanced in time with held inputs."""

    def __init__(self, topology, params, lining, generated_step=True, period_s=DEFAULT_PERIOD_S):
        self.topology = topology
        self.params = params
        self.lining = lining
        self.model, self.matrices = compile_model(topology, params, lining)
        self.names = tuple(topology.coordinates)
        n = len(self.names)
        self.restart(0.0)
        method = tableau(params.integration_method)
        lambdas = stability.eigenvalues(self.model, np.zeros(n), self.v)
        #: the step from the linearised driveline's eigenvalues for period_s (stability.model_step)
        self.model_step = stability.model_step(method, lambdas, period_s)
        #: the integration step [s]: params.step_s, or the model's when that is None
        self.step_s = self.model_step.step_s if params.step_s is None else params.step_s
        self._warn_if_unstable(method, lambdas)
        self._work = kernel.make_workspace(n, method)
        # the integration loop compiled with the Runge-Kutta step generated for this
        # topology and method, or the generic kernel: the same numbers to the last bit (tests)
        self.integrator = generated_integrator(self.model, method) if generated_step else kernel
        self._buf = np.empty((4, n))
        self._wbuf = np.empty((2, 4))
        self._advance_record = None      # integrator.advance_record's compiled entry point
        self._driving = self.names.index(topology.clutch_driving)
        self._driven = self.names.index(topology.clutch_driven)

    def _warn_if_unstable(self, method, lambdas):
        if not stability.is_stable(method, self.step_s, lambdas):
            limit = stability.stable_step_limit(method, lambdas)
            stiffest = min(lam.real for lam in lambdas)
            warnings.warn(stability.StepStabilityWarning(
                f'step_s = {self.step_s:g} s is beyond the stability limit of '
                f'{self.params.integration_method} on this driveline, {limit:.3g} s (its '
                f'stiffest mode decays at {stiffest:.3g} 1/s): expect divergence or nonsense'))

    def restart(self, t0_s):
        """Back to the initial state (Section 5: engine side at idle speed, the rest at rest,
        shafts unstressed, clutch open, energy books at zero) at time t0_s [s]."""
        n = len(self.names)
        self.t = float(t0_s)
        self.q = np.zeros(n)
        self.v = initial_speeds(self.topology, self.params.initial_engine_speed_rad_s)
        self.w = np.zeros(4)
        self.state = kernel.new_state()      # mode, armed, lock/unlock events, RK steps
        self.clamp_load = 0.0
        self.lining_temperature = 20.0

    def kernel_arguments(self):
        """(q, v, w, state, model, work, buf, wbuf): the arrays the integrator's compiled
        functions (kernel.advance's signature) work on, for a compiled loop of its own."""
        return self.q, self.v, self.w, self.state, self.model, self._work, self._buf, self._wbuf

    @classmethod
    def from_config(cls, topology=None, parameters=None, lining='new', generated_step=True,
                    period_s=DEFAULT_PERIOD_S, **overrides):
        """Build from files: topology YAML (default: the paper's powertrain), parameter
        YAML (default: the paper's) with overrides by field name, lining 'new' / 'worn' /
        CSV path; generated_step=False uses the generic kernel.rk_step; period_s [s]: the
        period the inputs change at, which the model's step divides."""
        topo = load_topology(topology if topology is not None else data_path(DEFAULT_TOPOLOGY))
        params = load_parameters(parameters, **overrides)
        return cls(topo, params, load_lining(lining), generated_step, period_s)

    @property
    def mode(self):
        return FrictionMode(int(self.state[0]['mode']))

    @property
    def lock_events(self):
        return int(self.state[0]['lock_events'])

    @property
    def unlock_events(self):
        return int(self.state[0]['unlock_events'])

    @property
    def rk_steps(self):
        return int(self.state[0]['rk_steps'])

    def _check_inputs(self, t_end, clamp_load_N, lining_temperature_C):
        if not t_end >= self.t:
            raise ValueError(f'advance: t_end = {t_end} s is before the current time {self.t} s')
        if not (math.isfinite(clamp_load_N) and clamp_load_N >= 0.0):
            raise ValueError(f'advance: clamp load must be finite and >= 0 N, got {clamp_load_N}')
        if not math.isfinite(lining_temperature_C):
            raise ValueError(f'advance: lining temperature must be finite, got {lining_temperature_C}')

    def _driver_inputs(self, engine_torque_demand_Nm, brake_torque_Nm):
        """(engine torque demand [N m], brake torque [N m]) as the kernel holds them: None =
        engine_mean_torque_Nm, the brake clamped to max_brake_torque_Nm; ValueError if bad."""
        demand = self.params.engine_mean_torque_Nm if engine_torque_demand_Nm is None \
            else engine_torque_demand_Nm
        if not (math.isfinite(demand) and math.isfinite(brake_torque_Nm) and brake_torque_Nm >= 0.0):
            raise ValueError(f'advance: the engine torque demand must be finite and the brake '
                             f'torque finite and >= 0 N m, got {demand} and {brake_torque_Nm}')
        return float(demand), min(float(brake_torque_Nm), self.params.max_brake_torque_Nm)

    def advance(self, t_end, clamp_load_N, lining_temperature_C, engine_torque_demand_Nm=None,
                brake_torque_Nm=0.0):
        """Integrate to t_end [s] holding clamp load [N], lining temperature [degC], the
        engine torque demand [N m] (None: engine_mean_torque_Nm of the parameters) and the
        service brake torque [N m, all wheels]; returns the DynamicsSample at t_end."""
        row = np.empty(kernel.record_width(len(self.names)))
        self.advance_record(t_end, clamp_load_N, lining_temperature_C, row,
                            engine_torque_demand_Nm, brake_torque_Nm)
        return self.sample_from_record(row)

    def set_driver_inputs(self, engine_torque_demand_Nm=None, brake_torque_Nm=0.0):
        """Hold an engine torque demand [N m] (None: engine_mean_torque_Nm) and a service
        brake torque [N m, >= 0, all wheels] from now on."""
        inputs = self.model.u
        inputs[kernel.U_ENGINE_DEMAND], inputs[kernel.U_BRAKE_TORQUE] = self._driver_inputs(
            engine_torque_demand_Nm, brake_torque_Nm)

    def advance_record(self, t_end, clamp_load_N, lining_temperature_C, row,
                       engine_torque_demand_Nm=None, brake_torque_Nm=0.0):
        """advance(), writing the state at t_end into row (record layout) instead of
        returning a DynamicsSample: the fast path of the coupled simulation, one compiled
        call per period. Returns whether every number of row is finite."""
        self._check_inputs(t_end, clamp_load_N, lining_temperature_C)
        demand, brake = self._driver_inputs(engine_torque_demand_Nm, brake_torque_Nm)
        self.clamp_load = float(clamp_load_N)
        self.lining_temperature = float(lining_temperature_C)
        t0, self.t = self.t, float(t_end)
        advance = self._advance_record
        if not contiguous_float64(row):
            advance = self.integrator.advance_record      # another kind of row: the dispatcher
        elif advance is None:
            # the kernel's version for this simulator's arrays and a contiguous float64 row,
            # called without the dispatcher from now on (clutch_common.compiled: 5 us a period)
            advance = self._advance_record = entry_point(
                self.integrator.advance_record, self.q, self.v, self.w, self.state, t0, self.t,
                self.step_s, self.clamp_load, self.lining_temperature, demand, brake,
                self.model, self._work, self._buf, self._wbuf, row)
        return advance(self.q, self.v, self.w, self.state, t0, self.t, self.step_s,
                       self.clamp_load, self.lining_temperature, demand, brake, self.model,
                       self._work, self._buf, self._wbuf, row)

    def run(self, t_ends, clamp_loads_N, lining_temperatures_C, engine_torque_demands_Nm=None,
            brake_torques_Nm=None, out=None):
        """Advance period after period (one compiled call): to t_ends[k] [s] with
        clamp_loads_N[k] [N], lining_temperatures_C[k] [degC] and the driver inputs held:
        engine_torque_demands_Nm[k] [N m] (NaN: not commanded, engine_mean_torque_Nm) and
        brake_torques_Nm[k] [N m, >= 0, above max_brake_torque_Nm clamped]; None: the driver
        inputs held now, in every period. Returns the record array (``out`` when given),
        shape (len(t_ends), kernel.record_width(n)), row k the state at t_ends[k] (read it
        with sample_from_record). Same numbers as set_driver_inputs() and advance() once per
        period."""
        t_ends = np.ascontiguousarray(t_ends, dtype=float)
        loads = np.ascontiguousarray(clamp_loads_N, dtype=float)
        temps = np.ascontiguousarray(lining_temperatures_C, dtype=float)
        u = self.model.u
        demands = (np.full(t_ends.shape, u[kernel.U_ENGINE_DEMAND]) if engine_torque_demands_Nm is None
                   else np.asarray(engine_torque_demands_Nm, dtype=float))
        demands = np.ascontiguousarray(np.where(np.isnan(demands), self.params.engine_mean_torque_Nm, demands))
        brakes = (np.full(t_ends.shape, u[kernel.U_BRAKE_TORQUE]) if brake_torques_Nm is None
                  else np.asarray(brake_torques_Nm, dtype=float))
        if not (t_ends.shape == loads.shape == temps.shape == demands.shape == brakes.shape
                and t_ends.ndim == 1):
            raise ValueError('run: t_ends, clamp loads, temperatures and driver inputs must be 1-D '
                             'of equal length')
        width = kernel.record_width(len(self.names))
        if out is not None and not (out.shape == (t_ends.size, width) and out.dtype == np.float64
                                    and out.flags.c_contiguous):
            raise ValueError(f'run: out must be a C-contiguous float64 array of shape '
                             f'({t_ends.size}, {width})')
        if t_ends.size == 0:
            return np.empty((0, width)) if out is None else out
        self._check_inputs(t_ends[0], 0.0, 0.0)
        if np.any(np.diff(t_ends) < 0) or not np.all(np.isfinite(loads) & (loads >= 0)) \
                or not np.all(np.isfinite(temps)):
            raise ValueError('run: times must increase, loads be finite and >= 0 N, '
                             'temperatures finite')
        if not (np.all(np.isfinite(demands)) and np.all(np.isfinite(brakes) & (brakes >= 0.0))):
            raise ValueError('run: the engine torque demands must be finite or NaN and the brake '
                             'torques finite and >= 0 N m')
        brakes = np.ascontiguousarray(np.minimum(brakes, self.params.max_brake_torque_Nm))
        records = np.empty((t_ends.size, width)) if out is None else out
        self.integrator.run_periods(self.q, self.v, self.w, self.state, self.t, t_ends, self.step_s,
                                     loads, temps, demands, brakes, self.model, self._work, self._buf,
                                     self._wbuf, records)
        self.t = float(t_ends[-1])
        self.clamp_load = float(loads[-1])
        self.lining_temperature = float(temps[-1])
        return records

    def record(self):
        """The current state as one record row (kernel.record_row layout)."""
        row = np.empty(kernel.record_width(len(self.names)))
        kernel.record_row(self.t, self.q, self.v, self.w, self.state, self.clamp_load,
                          self.lining_temperature, self.model, self._work, row)
        return row

    def sample(self):
        """The current state as a DynamicsSample (accelerations and torques evaluated now)."""
        return self.sample_from_record(self.record())

    def sample_from_record(self, row):
        """A DynamicsSample from a record row of this simulator (record() or run())."""
        n = len(self.names)
        r = kernel
        q = row[r.R_SCALARS:r.R_SCALARS + n]
        v = row[r.R_SCALARS + n:r.R_SCALARS + 2 * n]
        fw, disc = float(v[self._driving]), float(v[self._driven])
        slip = fw - disc
        return DynamicsSample(
            t=float(row[r.R_T]), names=self.names, angle=q.copy(), omega=v.copy(),
            alpha=row[r.R_SCALARS + 2 * n:r.R_SCALARS + 3 * n].copy(),
            engine_torque=float(row[r.R_ENGINE_TORQUE]),
            resistive_torque=float(row[r.R_ROAD_TORQUE]),
            vehicle_speed=float(row[r.R_VEHICLE_SPEED]), mode=FrictionMode(int(row[r.R_MODE])),
            friction_torque=float(row[r.R_FRICTION_TORQUE]), flywheel_speed=fw, disc_speed=disc,
            slip_speed=slip, sliding_speed=abs(slip) * self.params.sliding_speed_radius_m,
            friction_coefficient=float(row[r.R_MU]), clamp_load=float(row[r.R_CLAMP]),
            lining_temperature=float(row[r.R_TEMPERATURE]),
            friction_power=float(row[r.R_FRICTION_POWER]),
            friction_work=float(row[r.R_W_FRICTION]), engine_work=float(row[r.R_W_ENGINE]),
            damping_loss=float(row[r.R_W_DAMPING]), road_load_work=float(row[r.R_W_ROAD]),
            kinetic_energy=float(row[r.R_KINETIC]), potential_energy=float(row[r.R_POTENTIAL]),
            lining=self.lining.name)
