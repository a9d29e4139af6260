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
disc), solved in closed form with scalar arithmetic: no allocation per step.
"""
import math
from typing import NamedTuple

from clutch_thermal.convection import rotating_cylinder_coefficient, rotating_disc_coefficient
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

        self._t = 0.0
        self._work_J = 0.0
        self._initial_C = p.initial_temperature_C
        self._disc_C = self._flywheel_C = self._pp_C = p.initial_temperature_C
        self._generated_J = self._convected_J = self._conducted_out_J = 0.0
        self._speeds = None
        self._convection = None

    @classmethod
    def from_config(cls, parameters=None, lining='new', **overrides):
        """Network from a parameter file (shipped Gkinis 2019 set when None), a lining
        ('new' / 'worn') and ThermalParameters field overrides (e.g. ambient_temperature_C)."""
        return cls(load_parameters(parameters, lining, **overrides))

    @property
    def t(self):
        """Current simulation time [s]."""
        return self._t

    @property
    def friction_work(self):
        """Cumulative friction work consumed so far [J]."""
        return self._work_J

    def restart(self, t0_s, friction_work_J=0.0):
        """Set the time origin and the friction-work reference without changing temperatures
        (a node that first hears of the dynamics at t0 with work already done)."""
        if not (math.isfinite(t0_s) and math.isfinite(friction_work_J) and friction_work_J >= 0.0):
            raise ValueError(f'restart needs a finite t0 and friction work >= 0, '
                             f'got t0={t0_s!r} s, work={friction_work_J!r} J')
        self._t = float(t0_s)
        self._work_J = float(friction_work_J)

    def convection_conductances(self, flywheel_speed_rad_s, disc_speed_rad_s):
        """(disc->air, flywheel->air, flywheel->engine compartment, pressure plate->air) h A [W/K].

        Disc rims turn with the disc; flywheel and pressure plate with the flywheel.
        """
        p, w_f, w_d = self.params, flywheel_speed_rad_s, disc_speed_rad_s
        h_disc = (rotating_cylinder_coefficient(w_d, p.lining_inner_radius_m, p) * self._disc_inner_rim_m2
                  + rotating_cylinder_coefficient(w_d, p.lining_outer_radius_m, p) * self._disc_outer_rim_m2)
        h_face_fw = rotating_disc_coefficient(w_f, p.flywheel_outer_radius_m, p)
        h_fw_air = (h_face_fw * self._flywheel_uncovered_face_m2
                    + rotating_cylinder_coefficient(w_f, p.flywheel_outer_radius_m, p) * self._flywheel_rim_m2)
        h_fw_engine = h_face_fw * self._flywheel_engine_face_m2
        h_pp = (rotating_disc_coefficient(w_f, p.pressure_plate_outer_radius_m, p) * self._pp_face_m2
                + rotating_cylinder_coefficient(w_f, p.pressure_plate_inner_radius_m, p) * self._pp_inner_rim_m2
                + rotating_cylinder_coefficient(w_f, p.pressure_plate_outer_radius_m, p) * self._pp_outer_rim_m2)
        return h_disc, h_fw_air, h_fw_engine, h_pp

    def advance(self, t_end, friction_work_J, flywheel_speed_rad_s, disc_speed_rad_s):
        """Integrate to ``t_end`` [s] with the heat friction_work_J - previous work [J] spread
        evenly over the period, convection at the given face speeds [rad/s].

        Raises ValueError (network unchanged) when t_end is not after ``t``, the work is not
        finite or decreases, or a speed is not finite.
        """
        dt = t_end - self._t
        if not dt > 0.0 or not math.isfinite(dt):
            raise ValueError(f't_end must be finite and after t = {self._t!r} s, got {t_end!r} s')
        heat = friction_work_J - self._work_J
        if not heat >= 0.0 or not math.isfinite(heat):
            raise ValueError(f'friction work must be finite and non-decreasing: got {friction_work_J!r} J '
                             f'after {self._work_J!r} J')
        if not (math.isfinite(flywheel_speed_rad_s) and math.isfinite(disc_speed_rad_s)):
            raise ValueError(f'speeds must be finite, got flywheel {flywheel_speed_rad_s!r}, '
                             f'disc {disc_speed_rad_s!r} rad/s')
        speeds = (flywheel_speed_rad_s, disc_speed_rad_s)
        if speeds != self._speeds:
            self._speeds = speeds
            self._convection = self.convection_conductances(*speeds)
        h_d, h_f_air, h_f_eng, h_p = self._convection
        p = self.params
        t_air, t_eng = p.ambient_temperature_C, p.engine_compartment_temperature_C
        g_f, g_p = self.conductance_disc_flywheel_W_K, self.conductance_disc_pressure_plate_W_K
        g_crank, g_cover = p.crankshaft_conductance_W_K, p.clutch_cover_conductance_W_K
        c_d = self.capacity_disc_J_K / dt
        c_f = self.capacity_flywheel_J_K / dt
        c_p = self.capacity_pressure_plate_J_K / dt
        q_lining = self.lining_share * heat / dt          # both interfaces, Eq. (33) Z = 2
        q_steel = 0.5 * (heat / dt - q_lining)            # each of flywheel and pressure plate

        # Backward Euler of Eqs. (34)-(36) in increment form (rest stays exactly at rest):
        # a_i dT_i - sum_j G_ij dT_j = r_i, r_i = net heat rate into body i at the old temperatures
        t_d, t_f, t_p = self._disc_C, self._flywheel_C, self._pp_C
        a_d = c_d + g_f + g_p + h_d
        a_f = c_f + g_f + h_f_air + h_f_eng + g_crank
        a_p = c_p + g_p + h_p + g_cover
        r_d = q_lining + g_f * (t_f - t_d) + g_p * (t_p - t_d) - h_d * (t_d - t_air)
        r_f = q_steel - g_f * (t_f - t_d) - h_f_air * (t_f - t_air) - (h_f_eng + g_crank) * (t_f - t_eng)
        r_p = q_steel - g_p * (t_p - t_d) - (h_p + g_cover) * (t_p - t_air)
        d_disc = (r_d + g_f * r_f / a_f + g_p * r_p / a_p) / (a_d - g_f * g_f / a_f - g_p * g_p / a_p)
        disc = t_d + d_disc
        flywheel = t_f + (r_f + g_f * d_disc) / a_f
        pressure_plate = t_p + (r_p + g_p * d_disc) / a_p

        self._convected_J += dt * (h_d * (disc - t_air) + h_f_air * (flywheel - t_air)
                                   + h_f_eng * (flywheel - t_eng) + h_p * (pressure_plate - t_air))
        self._conducted_out_J += dt * (g_crank * (flywheel - t_eng) + g_cover * (pressure_plate - t_air))
        self._generated_J += heat
        self._disc_C, self._flywheel_C, self._pp_C = disc, flywheel, pressure_plate
        self._work_J = friction_work_J
        self._t = t_end
        return self.sample()

    def sample(self):
        """Current state as a ThermalSample, without advancing."""
        t0 = self._initial_C
        stored = (self.capacity_disc_J_K * (self._disc_C - t0)
                  + self.capacity_flywheel_J_K * (self._flywheel_C - t0)
                  + self.capacity_pressure_plate_J_K * (self._pp_C - t0))
        return ThermalSample(self._t, self._disc_C, self._flywheel_C, self._pp_C, self._generated_J,
                             stored, self._convected_J, self._conducted_out_J, self.lining)
