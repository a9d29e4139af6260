"""Lumped three-body thermal network of the dry clutch, Gkinis et al. (2019) Eqs. (32)-(36).

Bodies (each one bulk temperature, Eq. 32 ``m c dT/dt = sum q``):
  d  friction disc / lining (Eq. 34), f  flywheel (Eq. 35), p  pressure plate (Eq. 36).

Heat sign convention: every flow is named after where it goes and is > 0 in that
direction; the frictional heat of a period is the increase of the cumulative friction work
of ``clutch_contact`` (mechanical power dissipated at the interfaces, >= 0).

Heat paths::

    generated Q  --(Z = 2 interfaces, Q/2 each, Eq. 33)--> split at each interface:
        lining share  p * Q/2       (heat partition, parameters.heat_partition_to_lining or
        steel share   (1-p) * Q/2    the effusivity rule p = e_l / (e_l + e_s), e = sqrt(k rho c))
    d <-> f, d <-> p  conduction through half the lining, the contact conductance and half
                      the steel body (series resistances; Eq. 34 q_fd-fw, q_fd-pp)
    d  -> air         convection from inner and outer rims (q_fd,i, q_fd,o)
    f  -> air         convection from the outer rim and the uncovered clutch-side face
                      (q_fw,o, q_fw,i); engine side face to the engine compartment (q_fw,e)
    p  -> air         convection from inner and outer rims and the transmission side face
                      (q_pp,i, q_pp,o, q_pp,t)
    f  -> crankshaft  conduction out to the engine-compartment temperature
    p  -> cover       conduction out through the diaphragm spring / straps to ambient

Time stepping: backward (implicit) Euler over each period with the period's heat as a
constant rate. It is unconditionally stable, so a long gap is one step, and its discrete
energy balance closes by construction: with the increments defined at the new temperatures
(convected = dt * sum h A (T' - T_air), conducted out = dt * sum G (T' - T_env)),
``heat_generated == heat_stored + heat_convected + heat_conducted_out`` to round-off.
The 3x3 system is an arrow (flywheel and pressure plate are coupled only through the
disc), solved in closed form with scalar arithmetic: no allocation per step. The step is
compiled (clutch_thermal.network_step, one call per period): ThermalNetwork keeps its
state and coefficients in the flat arrays that step works on, so the compiled coupled loop
of clutch_bringup advances a network with the same function and the same numbers.
"""
import math
from typing import NamedTuple

import numpy as np

from clutch_common.compiled import entry_point
from clutch_thermal import network_step as step
from clutch_thermal.parameters import ThermalParameters, load_parameters


class ThermalSample(NamedTuple):
    """Temperatures [degC] at ``t`` [s] and cumulative heat [J] since the start.

    Maps 1:1 onto clutch_msgs/ClutchTemperatures.
    """

    t: float
    disc_temperature: float
    flywheel_temperature: float
    pressure_plate_temperature: float
    heat_generated: float
    heat_stored: float
    heat_convected: float
    heat_conducted_out: float
    lining: str


def effusivity(conductivity_W_mK, density_kg_m3, specific_heat_J_kgK):
    """Thermal effusivity sqrt(k rho c) [W s^0.5 / (m^2 K)]."""
    return math.sqrt(conductivity_W_mK * density_kg_m3 * specific_heat_J_kgK)


def lining_heat_share(params):
    """Fraction of the heat of an interface that enters the lining [-].

    The configured value, or the Blok (1937) / Charron (1943) partition of two
    semi-infinite bodies with equal contact temperature: e_l / (e_l + e_s).
    """
    if params.heat_partition_to_lining is not None:
        return params.heat_partition_to_lining
    e_lining = effusivity(params.lining_conductivity_W_mK, params.lining_density_kg_m3,
                          params.lining_specific_heat_J_kgK)
    e_steel = effusivity(params.steel_conductivity_W_mK, params.steel_density_kg_m3,
                         params.steel_specific_heat_J_kgK)
    return e_lining / (e_lining + e_steel)


def _annulus_area(inner_m, outer_m):
    return math.pi * (outer_m ** 2 - inner_m ** 2)


def _rim_area(radius_m, height_m):
    return 2.0 * math.pi * radius_m * height_m


class ThermalNetwork:
    """Stepper of the three-body network: ``.t``, ``.advance(...)``, ``.sample()``."""

    def __init__(self, params: ThermalParameters):
        self.params = params.validate()
        p = params
        self.lining = p.lining
        self.lining_share = lining_heat_share(p)

        # Heat capacities m c [J/K] (Eq. 32)
        lining_area = _annulus_area(p.lining_inner_radius_m, p.lining_outer_radius_m)
        self.capacity_disc_J_K = (p.lining_density_kg_m3 * lining_area * p.lining_thickness_m
                                  * p.lining_specific_heat_J_kgK)
        steel_c = p.steel_density_kg_m3 * p.steel_specific_heat_J_kgK
        self.capacity_flywheel_J_K = steel_c * p.flywheel_thickness_m * _annulus_area(
            p.flywheel_inner_radius_m, p.flywheel_outer_radius_m)
        self.capacity_pressure_plate_J_K = steel_c * p.pressure_plate_thickness_m * _annulus_area(
            p.pressure_plate_inner_radius_m, p.pressure_plate_outer_radius_m)

        # Conduction lining <-> steel through one friction face [W/K] (q_fd-fw, q_fd-pp)
        def face_conductance(steel_thickness_m):
            resistance = (0.5 * p.lining_thickness_m / p.lining_conductivity_W_mK
                          + 1.0 / p.contact_conductance_W_m2K
                          + 0.5 * steel_thickness_m / p.steel_conductivity_W_mK) / lining_area
            return 1.0 / resistance
        self.conductance_disc_flywheel_W_K = face_conductance(p.flywheel_thickness_m)
        self.conductance_disc_pressure_plate_W_K = face_conductance(p.pressure_plate_thickness_m)

        # Exposed areas [m^2]
        self._disc_inner_rim_m2 = _rim_area(p.lining_inner_radius_m, p.lining_thickness_m)
        self._disc_outer_rim_m2 = _rim_area(p.lining_outer_radius_m, p.lining_thickness_m)
        self._flywheel_engine_face_m2 = _annulus_area(p.flywheel_inner_radius_m, p.flywheel_outer_radius_m)
        self._flywheel_uncovered_face_m2 = (
            _annulus_area(p.flywheel_inner_radius_m, min(p.lining_inner_radius_m, p.flywheel_outer_radius_m))
            + _annulus_area(min(p.lining_outer_radius_m, p.flywheel_outer_radius_m), p.flywheel_outer_radius_m))
        self._flywheel_rim_m2 = _rim_area(p.flywheel_outer_radius_m, p.flywheel_thickness_m)
        self._pp_face_m2 = _annulus_area(p.pressure_plate_inner_radius_m, p.pressure_plate_outer_radius_m)
        self._pp_inner_rim_m2 = _rim_area(p.pressure_plate_inner_radius_m, p.pressure_plate_thickness_m)
        self._pp_outer_rim_m2 = _rim_area(p.pressure_plate_outer_radius_m, p.pressure_plate_thickness_m)

        self.coefficients = self._coefficients(p)
        #: the stepped state (network_step.S_*): time, work consumed, temperatures, books
        self.state = np.zeros(step.N_STATE)
        self.state[[step.S_DISC, step.S_FLYWHEEL, step.S_PRESSURE_PLATE]] = p.initial_temperature_C
        #: network_step.advance for these two arrays and floats, without numba's dispatcher
        #: (clutch_common.compiled), made at the first advance
        self._advance = None

    def _coefficients(self, p):
        """What the compiled step needs of the parameters, as network_step.C_* (the squares
        and Pr^(1/3) of the convection correlations computed here, once)."""
        c = np.zeros(step.N_COEFFICIENTS)
        c[step.C_CAPACITY_DISC] = self.capacity_disc_J_K
        c[step.C_CAPACITY_FLYWHEEL] = self.capacity_flywheel_J_K
        c[step.C_CAPACITY_PRESSURE_PLATE] = self.capacity_pressure_plate_J_K
        c[step.C_G_DISC_FLYWHEEL] = self.conductance_disc_flywheel_W_K
        c[step.C_G_DISC_PRESSURE_PLATE] = self.conductance_disc_pressure_plate_W_K
        c[step.C_G_CRANKSHAFT] = p.crankshaft_conductance_W_K
        c[step.C_G_COVER] = p.clutch_cover_conductance_W_K
        c[step.C_LINING_SHARE] = self.lining_share
        c[step.C_T_AIR] = p.ambient_temperature_C
        c[step.C_T_ENGINE] = p.engine_compartment_temperature_C
        c[step.C_T_INITIAL] = p.initial_temperature_C
        c[step.C_AIR_VISCOSITY] = p.air_kinematic_viscosity_m2_s
        c[step.C_AIR_CONDUCTIVITY] = p.air_conductivity_W_mK
        c[step.C_PRANDTL_CBRT] = p.air_prandtl ** (1.0 / 3.0)
        c[step.C_NATURAL] = p.natural_convection_W_m2K
        c[step.C_FIXED] = math.nan if p.fixed_convection_W_m2K is None else p.fixed_convection_W_m2K
        for radius, at in ((p.flywheel_outer_radius_m, step.C_FLYWHEEL_R),
                           (p.pressure_plate_outer_radius_m, step.C_PP_R)):
            c[at], c[at + 1] = radius, radius ** 2
        for radius, at in ((p.lining_inner_radius_m, step.C_LINING_INNER_D),
                           (p.lining_outer_radius_m, step.C_LINING_OUTER_D),
                           (p.flywheel_outer_radius_m, step.C_FLYWHEEL_D),
                           (p.pressure_plate_inner_radius_m, step.C_PP_INNER_D),
                           (p.pressure_plate_outer_radius_m, step.C_PP_OUTER_D)):
            diameter = 2.0 * radius
            c[at], c[at + 1] = diameter, diameter ** 2
        c[step.C_A_DISC_INNER_RIM] = self._disc_inner_rim_m2
        c[step.C_A_DISC_OUTER_RIM] = self._disc_outer_rim_m2
        c[step.C_A_FLYWHEEL_ENGINE_FACE] = self._flywheel_engine_face_m2
        c[step.C_A_FLYWHEEL_UNCOVERED_FACE] = self._flywheel_uncovered_face_m2
        c[step.C_A_FLYWHEEL_RIM] = self._flywheel_rim_m2
        c[step.C_A_PP_FACE] = self._pp_face_m2
        c[step.C_A_PP_INNER_RIM] = self._pp_inner_rim_m2
        c[step.C_A_PP_OUTER_RIM] = self._pp_outer_rim_m2
        return c

    @classmethod
    def from_config(cls, parameters=None, lining='new', **overrides):
        """Network from a parameter file (shipped Gkinis 2019 set when None), a lining
        ('new' / 'worn') and ThermalParameters field overrides (e.g. ambient_temperature_C)."""
        return cls(load_parameters(parameters, lining, **overrides))

    @property
    def t(self):
        """Current simulation time [s]."""
        return float(self.state[step.S_T])

    @property
    def friction_work(self):
        """Cumulative friction work consumed so far [J]."""
        return float(self.state[step.S_WORK])

    def restart(self, t0_s, friction_work_J=0.0):
        """Set the time origin and the friction-work reference without changing temperatures
        (a node that first hears of the dynamics at t0 with work already done)."""
        if not (math.isfinite(t0_s) and math.isfinite(friction_work_J) and friction_work_J >= 0.0):
            raise ValueError(f'restart needs a finite t0 and friction work >= 0, '
                             f'got t0={t0_s!r} s, work={friction_work_J!r} J')
        self.state[step.S_T] = float(t0_s)
        self.state[step.S_WORK] = float(friction_work_J)

    def convection_conductances(self, flywheel_speed_rad_s, disc_speed_rad_s):
        """(disc->air, flywheel->air, flywheel->engine compartment, pressure plate->air) h A [W/K].

        Disc rims turn with the disc; flywheel and pressure plate with the flywheel.
        """
        return step.convection_conductances(self.coefficients, float(flywheel_speed_rad_s),
                                            float(disc_speed_rad_s))

    def advance(self, t_end, friction_work_J, flywheel_speed_rad_s, disc_speed_rad_s):
        """Integrate to ``t_end`` [s] with the heat friction_work_J - previous work [J] spread
        evenly over the period, convection at the given face speeds [rad/s] (one call of
        the compiled network_step.advance).

        Raises ValueError (network unchanged) when t_end is not after ``t``, the work is not
        finite or decreases, or a speed is not finite.
        """
        if self._advance is None:
            self._advance = entry_point(step.advance, self.state, self.coefficients, 0.0, 0.0, 0.0, 0.0)
        code = self._advance(self.state, self.coefficients, float(t_end), float(friction_work_J),
                             float(flywheel_speed_rad_s), float(disc_speed_rad_s))
        if code != step.OK:
            raise ValueError(self.step_problem(code, t_end, friction_work_J, flywheel_speed_rad_s,
                                               disc_speed_rad_s))
        return self.sample()

    def load_compiled(self):
        """Load the compiled step (numba's cache, or a compile the first time) now rather than
        at the first advance: a node does this at start-up, before its first period."""
        step.advance(self.state.copy(), self.coefficients, self.t + 1.0, self.friction_work, 0.0, 0.0)

    def step_problem(self, code, t_end, friction_work_J, flywheel_speed_rad_s, disc_speed_rad_s):
        """The message of a network_step.advance return code other than OK."""
        if code == step.BAD_TIME:
            return f't_end must be finite and after t = {self.t!r} s, got {t_end!r} s'
        if code == step.BAD_WORK:
            return (f'friction work must be finite and non-decreasing: got {friction_work_J!r} J '
                    f'after {self.friction_work!r} J')
        return (f'speeds must be finite, got flywheel {flywheel_speed_rad_s!r}, '
                f'disc {disc_speed_rad_s!r} rad/s')

    def sample(self):
        """Current state as a ThermalSample, without advancing."""
        t, _, disc, flywheel, pressure_plate, generated, stored, convected, conducted = self.state.tolist()
        return ThermalSample(t, disc, flywheel, pressure_plate, generated, stored, convected,
                             conducted, self.lining)
